"""``quixote stories learn``: written stories -> a folder of events, plot graph, clean corpus,
mapping, pictures and report. Registered under ``quixote stories``, which without a
subcommand still enumerates the plot graph."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from agents.story_learning.clustering_names import (
    CLUSTERINGS,
    DEFAULT_CLUSTERING,
    named_clustering,
)

__all__ = ["register_stories_subcommands"]


def register_stories_subcommands(stories: argparse.ArgumentParser) -> argparse._SubParsersAction:
    """Add the subcommands of ``quixote stories``; return their subparsers."""
    subcommands = stories.add_subparsers(dest="stories_command", metavar="SUBCOMMAND")
    learn = subcommands.add_parser(
        "learn", help="learn events, a plot graph, a clean corpus and a mapping from "
                      "stories written in English",
        description="Cluster the sentences of written stories into events, learn their "
                    "order, exclusions and optional events, keep the stories the graph "
                    "allows, match the events onto the world's actions and report what the "
                    "agent would do. Writes DIR/events.json, plot_graph.toml, stories.jsonl, "
                    "mapping.toml, plot_graph.png, plot_graph.svg and report.md.",
    )
    learn.add_argument("file", metavar="FILE", help="the stories")
    learn.add_argument("--out", metavar="DIR", required=True, help="folder to write (an "
                       "earlier run's folder is replaced, a folder of other files refused; "
                       "nothing is written on error)")
    learn.add_argument("--format", choices=("auto", "plain", "numbered", "jsonl"),
                       default="auto", help="the file's format (default: guessed)")
    learn.add_argument("--matcher", choices=("sentences", "vectors"), default="sentences",
                       help="how events become actions: sentences (default) grounds each "
                            "event in the sentences the world file gives for each action "
                            "(says) by what its own sentences say, with the sentence encoder; "
                            "vectors matches its name by averaged word vectors and a threshold "
                            "(Pharmacy World only; the only one without the encoder, as with "
                            "--sentences none)")
    learn.add_argument("--vectors", choices=("auto", "glove", "lexical"), default="auto",
                       help="word vectors of the event-to-action matcher: GloVe 6B 50d (the "
                            "glove extra) or the lexical fallback, which knows spelling only; "
                            "auto (default): GloVe when installed, else the fallback, saying so")
    learn.add_argument("--labels", choices=("events", "actions"), default="events",
                       help="match against the hand-made mapping's story events (default) "
                            "or the world's action labels")
    learn.add_argument("--world", metavar="FILE", help="the world file whose actions the "
                       "events become (default: Pharmacy World)")
    learn.add_argument("--map", metavar="FILE", help="the map the agent is checked on "
                       "(default: the world's)")
    _add_clustering_arguments(learn)
    learn.set_defaults(handler=_learn)
    evaluate = subcommands.add_parser(
        "evaluate", help="score the events learned from stories against a gold clustering",
        description="Cluster the sentences of FILE into events and score them against GOLD "
                    "(lines '@ <event>', then '<id> <sentence>', then '###'): purity, inverse "
                    "purity, B-cubed precision/recall/F1 and the adjusted Rand index on the "
                    "gold file's sentences, and the precision and recall of the learned "
                    "precedence against the precedence learned from the gold events.",
    )
    evaluate.add_argument("file", metavar="FILE", help="the stories")
    evaluate.add_argument("--gold", metavar="GOLD", required=True, help="the gold clustering")
    evaluate.add_argument("--format", choices=("auto", "plain", "numbered", "jsonl"),
                          default="auto", help="the stories' format (default: guessed)")
    _add_clustering_arguments(evaluate)
    evaluate.add_argument("--json", action="store_true",
                          help='print {"clusters": {...}, "ordering": {...}}')
    evaluate.set_defaults(handler=_evaluate)
    return subcommands


def _add_clustering_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sentences", choices=("minilm", "none"), default="minilm",
                        help="sentence encoder of the clustering: all-MiniLM-L6-v2 (the embed "
                             "extra; default, warns and goes on without it when it is not "
                             "installed) or none: the classic pipeline, which starts faster "
                             "and tells fewer paraphrases apart from other events")
    parser.add_argument("--clustering", choices=CLUSTERINGS, default=DEFAULT_CLUSTERING,
                        help="one-cut (default): average linkage cut once; consensus: the "
                             "events that 144 settings of the constants agree on, the best "
                             "configuration on the crowd corpora, a few seconds slower")


def _learn(args: argparse.Namespace) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.story_learning.drawing_process import DrawingProcess

    # Both pictures beside (a second or two for a hundred events), from the plot graph on.
    with _encoder(args) as encoder, DrawingProcess() as painter:
        return _learn_with(args, encoder, painter)


def _encoder(args: argparse.Namespace):
    """The sentence encoder, loading in its own process from now on (while this one loads the
    parser and parses), as a context that ends it; or none (``--sentences none``, or the
    extra missing)."""
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.story_learning.encoder_process import start_sentence_encoder

    encoder = start_sentence_encoder("none" if args.sentences == "none" else "minilm")
    return contextlib.nullcontext() if encoder is None else encoder


def _learn_with(args: argparse.Namespace, encoder, painter) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.story_learning.output_folder import write_output_folder
    from agents.story_learning.pipeline import learn_stories
    from agents.story_learning.reading import read_stories

    vectors = args.vectors
    if vectors == "auto":
        # the subcommand's own stage, loaded when it runs: quixote --help stays fast
        from agents.word_vectors import GLOVE_MISSING, installed_vectors

        vectors = installed_vectors()
        if vectors == "lexical":
            print(f"WARNING: {GLOVE_MISSING}", file=sys.stderr)
    corpus = read_stories(args.file, args.format)
    learned = learn_stories(corpus, clustering_config=_clustering_config(args, encoder),
                            vectors=vectors, labels=args.labels, map_path=args.map,
                            encoder=encoder, painter=painter,
                            matcher="vectors" if encoder is None else args.matcher,
                            world_path=args.world)
    out = write_output_folder(learned, args.out)
    g = learned.graph
    print(f"{len(corpus.stories)} stories, {corpus.sentence_count} sentences -> "
          f"{len(learned.clustering.events)} events ({len(learned.clustering.discarded)} "
          f"sentences discarded); plot graph of {len(g.nodes)} nodes, {len(g.precedence)} "
          f"links, {len(g.exclusions)} exclusions; {len(g.kept)} stories kept, "
          f"{len(g.dropped)} dropped; tree {learned.tree.n_nodes} nodes; "
          f"{len(learned.proposed.unmatched)} events unmatched -> {out}")
    for check in learned.checks:
        verdict = "acceptable" if check.acceptable else f"NOT acceptable: {check.problem}"
        print(f"  exact agent {check.condition}: {verdict}")
    for warning in learned.warnings:
        print(f"WARNING: {warning}", file=sys.stderr)
    if learned.empty:
        print(f"quixote stories learn: error: the tree is empty; see {Path(out, 'report.md')}",
              file=sys.stderr)
        return 1
    return 0


def _evaluate(args: argparse.Namespace) -> int:

    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.story_learning.evaluation import evaluate_files, evaluation_text

    with _encoder(args) as encoder:
        result = evaluate_files(args.file, args.gold, args.format,
                                _clustering_config(args, encoder),
                                encoder)
    print(json.dumps(result.to_json()) if args.json else evaluation_text(result))
    return 0


def _clustering_config(args: argparse.Namespace, encoder):
    """The shipped constants; the classic pipeline's without an encoder (``--sentences none``,
    or the extra missing, which :func:`_encoder` has already said); by the consensus grid
    with ``--clustering consensus``."""
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.story_learning.clustering_config import ClusteringConfig, classic

    config = classic() if args.sentences == "none" or encoder is None else ClusteringConfig()
    return named_clustering(args.clustering, config)
