"""Sentences -> events, measured against crowd corpora with gold clusterings; and its cost.

Every sub-folder of ``--corpora DIR`` that holds a stories file (numbered format, its name
containing "stories") and a gold file (name containing "gold") is one corpus. For each, the
table gives the baseline (TF-IDF of lemmas, average linkage at one fixed cut), the default
configuration (with the sentence encoder of the ``embed`` extra), the best configuration (the
consensus of a grid of settings, ``--clustering consensus``), the classic pipeline that runs
without that extra, and the lexical fallback that runs with no extra at all, with constants
fixed for all corpora:

    python benchmarks/stories.py --corpora /tmp/crowd
    python benchmarks/stories.py --corpora /tmp/crowd --choose coffee   # how they were chosen
    python benchmarks/stories.py --corpora /tmp/crowd --choose coffee --grid story
    python benchmarks/stories.py --corpora /tmp/crowd --scale            # 1k / 10k / 100k
    # with movie and new_movie in the folder too:
    python benchmarks/stories.py --corpora /tmp/crowd --choose airport,coffee,movie,new_movie,robbery --grid consensus

``--choose NAMES`` runs the grid search that chose the constants on the named corpora only
(mean B-cubed F1) and prints the winners and their scores on every corpus, so a figure on a
corpus the grid did not see is a held-out one. ``--scale`` resamples whole stories of every
corpus (sentences as written) to 1,000, 10,000 and 100,000 sentences, writes each in the
numbered format and times ``quixote stories learn`` on it end to end (a fresh process: models
loaded, parse, events, graph, clean corpus, mapping, the exact agent's check, pictures and
report), with peak memory, for the default, the classic pipeline (``--sentences none``) and
the best configuration (``--clustering consensus``). Run it from the project's folder (it
runs ``python -m quixote``).

The grid of ``--choose`` searched the sentence encoder's weight with the other constants; the
classic pipeline's constants (``agents.story_learning.clustering.CLASSIC``) are the winners of
the same grid without it. ``--grid story`` was run after the first grid: on coffee, the
contrast penalty ties (0.0 to 0.3 give the same F1 there) and the shipped 0.3 was kept from
the earlier search, in which it won. ``--grid consensus`` chose the best configuration's
grid and cut (``CONSENSUS_GRID``, the shipped constants around them) on the five corpora
other than restaurant; on coffee alone it chooses the same grid and the cut 0.7.
"""

from __future__ import annotations

import argparse
import itertools
import json
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
from machine_load import load_average

from agents.story_learning.clustering import cluster_events, sentence_space
from agents.story_learning.clustering_config import CONSENSUS, ClusteringConfig, classic, consensus
from agents.story_learning.evaluation import cluster_scores, evaluate, read_gold
from agents.story_learning.parsing import load_parser
from agents.story_learning.reading import read_stories
from agents.story_learning.sentence_vectors import load_sentence_encoder
from agents.story_learning.written import Sentence, WrittenCorpus, WrittenStory

BASELINE = ClusteringConfig(verb_object_weight=0.0, vectors_weight=0.0, same_story_penalty=0.0,
                            position_penalty=0.0, subject_penalty=0.0, contrast_penalty=0.0,
                            max_shared_stories=1.0, threshold=0.8, vectors="none",
                            sentence_weight=0.0)
"""TF-IDF of lemmas alone, average linkage, one cut (its threshold chosen like the others)."""
DEFAULT = ClusteringConfig()
BEST = consensus(DEFAULT)
"""The best configuration the project ships (``--clustering consensus``; docs/stories-and-agents.md
says why it is not the default)."""

GRID = {
    "sentence_weight": (0.0, 0.5, 1.0, 2.0),
    "verb_object_weight": (0.5, 1.0),
    "vectors_weight": (0.0, 0.5),
    "subject_penalty": (0.0, 0.3, 0.5, 0.8),
    "same_story_penalty": (0.0, 0.2, 0.4, 0.6),
    "position_penalty": (0.5, 0.7, 1.0),
    "threshold": (0.75, 0.8, 0.85, 0.9, 0.95, 1.0),
}
"""The constants searched by ``--choose`` (an earlier, coarser search found the optimum
inside these ranges)."""
STORY_GRID = {
    "contrast_penalty": (0.0, 0.1, 0.2, 0.3, 0.5),
    "max_shared_stories": (1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2),
    "min_shared_stories": (1, 2, 3, 5),
}
"""The constants of the story constraint and of the contrast penalty, searched by ``--choose
NAMES --grid story`` with every other constant at its default (chosen before them); on a tie
the smaller penalty and the weaker constraint win."""


_ENCODER = ("sentence_weight", (0.5, 1.0, 2.0))
_PARSE = ("verb_object_weight", (0.5, 1.0))
_POSITION = ("position_penalty", (0.5, 0.7, 1.0))
_CUTS = ("threshold", (0.7, 0.75, 0.8, 0.85))
CONSENSUS_GRID = {
    "consensus": (
        (_ENCODER, ("threshold", (0.7, 0.75, 0.8))),
        (("threshold", (0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9)),),
        (_ENCODER, _PARSE, _CUTS, _POSITION),
        (_ENCODER, _PARSE, ("threshold", (0.7, 0.75, 0.8, 0.85, 0.9)), _POSITION),
        (_ENCODER, _PARSE, _CUTS, ("same_story_penalty", (0.2, 0.4, 0.6))),
        (_ENCODER, _PARSE, _CUTS, ("subject_penalty", (0.0, 0.3, 0.5))),
        (_ENCODER, _PARSE, _CUTS, _POSITION, ("same_story_penalty", (0.2, 0.4, 0.6))),
        (("sentence_weight", (0.0, 0.5, 1.0, 2.0)), _PARSE, _POSITION,
         ("threshold", (0.75, 0.8, 0.85, 0.9, 0.95, 1.0))),
        CONSENSUS["consensus"],
    ),
    "consensus_cut": (0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7),
}
"""The consensus grids and cuts searched by ``--choose NAMES --grid consensus`` (each grid
varies some of the constants around their defaults; the last is the one shipped)."""


def find_corpora(root: Path) -> dict[str, tuple[Path, Path]]:
    """Corpus name -> (stories file, gold file), for every sub-folder holding both."""
    found = {}
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        files = [f for f in folder.iterdir() if f.suffix == ".txt"]
        stories = [f for f in files if "stories" in f.name.lower()]
        gold = [f for f in files if "gold" in f.name.lower()]
        if len(stories) == 1 and len(gold) == 1:
            found[folder.name] = (stories[0], gold[0])
    if not found:
        raise SystemExit(f"no corpus in {root}: expected sub-folders with a *stories*.txt and "
                         "a *gold*.txt")
    return found


def scores_row(name: str, label: str, corpus, gold, config, space, seconds=None) -> dict:
    start = time.perf_counter()
    result = evaluate(cluster_events(corpus, config, space=space), gold)
    row = {"corpus": name, "config": label, **result.to_json()["clusters"],
           "order_p": result.ordering.precision, "order_r": result.ordering.recall,
           "order_all_p": result.ordering_all_sentences.precision,
           "order_all_r": result.ordering_all_sentences.recall,
           "seconds": (seconds or 0.0) + time.perf_counter() - start}
    return row


def print_table(rows: list[dict]) -> None:
    header = ("corpus", "config", "sentences", "events", "purity", "inv.pur", "B3 P", "B3 R",
              "B3 F1", "ARI", "order P", "order R", "order P (all)", "order R (all)",
              "seconds")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        cells = [r["corpus"], r["config"], str(r["sentences"]), str(r["events"])]
        cells += [f"{r[k]:.3f}" for k in ("purity", "inverse_purity", "bcubed_precision",
                                          "bcubed_recall", "bcubed_f1", "ari", "order_p",
                                          "order_r", "order_all_p", "order_all_r")]
        cells.append(f"{r['seconds']:.1f}")
        print("| " + " | ".join(cells) + " |")


def table(corpora: dict[str, tuple[Path, Path]]) -> None:
    parser, encoder = load_parser("spacy"), load_sentence_encoder()
    rows = []
    for name, (stories_path, gold_path) in corpora.items():
        start = time.perf_counter()
        corpus, gold = read_stories(stories_path), read_gold(gold_path)
        space = sentence_space(corpus, replace(DEFAULT, sentence_weight=1.0), parser,
                               encoder=encoder)
        prepared = time.perf_counter() - start
        base_space = sentence_space(corpus, BASELINE, parser)
        rows.append(scores_row(name, "baseline", corpus, gold, BASELINE, base_space, prepared))
        rows.append(scores_row(name, "default", corpus, gold, DEFAULT, space, prepared))
        rows.append(scores_row(name, "best (consensus)", corpus, gold, BEST, space,
                               prepared))
        rows.append(scores_row(name, "classic (no sentence encoder)", corpus, gold,
                               classic(DEFAULT), space, prepared))
        fallback = classic(replace(DEFAULT, parser="lexical"))
        start = time.perf_counter()
        fallback_space = sentence_space(corpus, fallback)
        rows.append(scores_row(name, "lexical fallback (no extra)", corpus, gold, fallback,
                               fallback_space, time.perf_counter() - start))
        # The path past max_points: half of the distinct sentences clustered, the rest assigned.
        for label, config in (("default", DEFAULT), ("best", BEST)):
            half = replace(config, max_points=len(space.weights) // 2)
            rows.append(scores_row(name, f"{label}, half sampled", corpus, gold, half, space,
                                   prepared))
    print_table(rows)
    print("\norder P/R: the learned order on the gold file's sentences, as the gold order and "
          "the cluster scores; (all): learned from every sentence of the stories")
    print("seconds: reading, parsing and features of the corpus (model loaded once before), "
          "plus clustering and scoring. 'half sampled': all-pairs clustering of a random half "
          "of the distinct sentences, the others joining their nearest one's event (the path "
          "taken past max_points distinct sentences)")


def choose(corpora: dict[str, tuple[Path, Path]], names: list[str], grid: dict = GRID) -> None:
    """Grid search of ``grid`` on ``names`` only; print the winner and its scores everywhere."""
    parser, encoder = load_parser("spacy"), load_sentence_encoder()
    prepared = {}
    for name, (stories_path, gold_path) in corpora.items():
        corpus = read_stories(stories_path)
        with_vectors = replace(DEFAULT, vectors="glove", vectors_weight=1.0)
        prepared[name] = (corpus, read_gold(gold_path),
                          sentence_space(corpus, with_vectors, parser, encoder=encoder))
    unknown = set(names) - set(prepared)
    if unknown:
        raise SystemExit(f"--choose: no corpus {sorted(unknown)}; found {sorted(prepared)}")

    def mean_f1(config: ClusteringConfig, on: list[str]) -> float:
        return float(np.mean([cluster_scores(cluster_events(c, config, space=s), g).bcubed_f1
                              for c, g, s in (prepared[n] for n in on)]))

    keys = list(grid)
    best, best_f1 = None, -1.0
    for values in itertools.product(*(grid[k] for k in keys)):
        config = replace(DEFAULT, **dict(zip(keys, values, strict=True)))
        f1 = mean_f1(config, names)
        if f1 > best_f1:
            best, best_f1 = config, f1
    base, base_f1 = None, -1.0
    for threshold in GRID["threshold"] + (0.95,):
        config = replace(BASELINE, threshold=threshold)
        f1 = mean_f1(config, names)
        if f1 > base_f1:
            base, base_f1 = config, f1
    print(f"chosen on {names}: " + json.dumps({k: getattr(best, k) for k in keys}))
    print(f"baseline threshold chosen on {names}: {base.threshold}")
    rows = []
    for name, (corpus, gold, space) in prepared.items():
        tag = "" if name in names else " (held out)"
        rows.append(scores_row(name + tag, "baseline", corpus, gold, base, space))
        rows.append(scores_row(name + tag, "chosen", corpus, gold, best, space))
    print_table(rows)


def resampled(corpora: dict[str, tuple[Path, Path]], size: int, seed: int = 0) -> WrittenCorpus:
    """Whole stories drawn at random from every corpus until ``size`` sentences."""
    pool = [story for stories_path, _ in corpora.values()
            for story in read_stories(stories_path).stories]
    rng = np.random.default_rng(seed)
    stories, count = [], 0
    while count < size:
        story = pool[rng.integers(len(pool))]
        sid = str(len(stories) + 1)
        take = story.sentences[:size - count]
        stories.append(WrittenStory(sid, tuple(
            Sentence(id=f"{sid}.{i + 1}", story=sid, position=i, text=s.text)
            for i, s in enumerate(take))))
        count += len(take)
    return WrittenCorpus(tuple(stories), f"<{size} resampled sentences>")


def write_numbered(corpus: WrittenCorpus, path: Path) -> None:
    """``corpus`` in the numbered format (ids 0, 1, ... in file order), as the crowd's files."""
    lines, n = [], 0
    for story in corpus.stories:
        for sentence in story.sentences:
            lines.append(f"{n} {' '.join(sentence.text.split())}")
            n += 1
        lines.append("###")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def scale(corpora_dir: Path, sizes=(1_000, 10_000, 100_000)) -> None:
    """``quixote stories learn`` end to end (a fresh process: imports, models, parse, events,
    graph, clean corpus, mapping, the exact agent's check, pictures, report) on resampled
    corpora, wall time and the largest process's peak memory."""
    print("| configuration | sentences | distinct texts | seconds, whole command | "
          "peak memory (largest process) | events |")
    print("|---|---|---|---|---|---|")
    corpora = find_corpora(corpora_dir)
    with tempfile.TemporaryDirectory() as tmp:
        for size in sizes:
            corpus = resampled(corpora, size)
            path = Path(tmp, f"stories-{size}.txt")
            write_numbered(corpus, path)
            distinct = len({" ".join(s.text.split()) for s in corpus.sentences()})
            for config, extra in (("default", []), ("classic", ["--sentences", "none"]),
                                  ("best (consensus)", ["--clustering", "consensus"])):
                out = Path(tmp, f"out-{size}-{config}")
                before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
                start = time.perf_counter()
                run = subprocess.run([sys.executable, "-m", "quixote", "stories", "learn",
                                      str(path), "--out", str(out), *extra],
                                     capture_output=True, text=True)
                wall = time.perf_counter() - start
                # Exit 1: the tree came out empty (crowd errands are not Pharmacy World's).
                if run.returncode not in (0, 1) or not (out / "events.json").is_file():
                    raise SystemExit(f"stories learn failed ({run.returncode}):\n{run.stderr}")
                peak = max(before, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
                events = len(json.loads((out / "events.json").read_text())["events"])
                print(f"| {config} | {corpus.sentence_count:,} | {distinct:,} | {wall:.1f} | "
                      f"{peak / 1024:.0f} MB | {events} |")
    print("\npeak memory: the largest of the command's processes so far in this run (the "
          "default's encoder runs in a second process)")


GRIDS = {"all": GRID, "story": STORY_GRID, "consensus": CONSENSUS_GRID}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpora", type=Path, required=True, metavar="DIR")
    parser.add_argument("--choose", metavar="NAMES", help="comma-separated corpora to choose "
                        "the constants on")
    parser.add_argument("--grid", choices=tuple(GRIDS), default="all",
                        help="with --choose: every constant, the story constraint's only, or "
                             "the consensus grid and its cut")
    parser.add_argument("--scale", action="store_true", help="time 1k/10k/100k sentences")
    args = parser.parse_args()
    print(f"load average {load_average()}", flush=True)
    if args.choose:
        choose(find_corpora(args.corpora), args.choose.split(","), GRIDS[args.grid])
    elif args.scale:
        scale(args.corpora)
    else:
        print("configurations: " + json.dumps({"baseline": asdict(BASELINE),
                                               "default": asdict(DEFAULT),
                                               "classic": asdict(classic(DEFAULT)),
                                               "best": asdict(BEST)}))
        table(find_corpora(args.corpora))
        print(f"load average {load_average()}")


if __name__ == "__main__":
    main()
