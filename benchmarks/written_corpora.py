"""The free-text pipeline on corpora it was not written beside (``benchmarks/corpora/``).

Each corpus is a writer's labelled stories (``stories.jsonl``: sentences with their gold
events). It is given to the pipeline as a person would type it: ``stories.txt``, a story a
block, a sentence a line or one paragraph as the writer laid it out. The sentences the
reader splits are then matched back to the writer's by their place in the story, so that
the gold events follow the reader's own sentence ids (a sentence the reader splits in two
gives both halves its label; ``Other`` sentences are in no gold event).

Per corpus it prints: B-cubed F1 of the events against the gold ones, ordering precision and
recall, stories kept, events mapped, movement events mapped to the opposite direction (an
event whose gold majority is "Go To X" mapped to leaving X, or "Leave X" to going in), and
the agents per condition judged against the hand-made corpus and mapping: value iteration's
and Q-learning's with ``--expected-outcomes --optimistic`` (seed 0, 200,000 episodes).

    python benchmarks/written_corpora.py [--split dev|heldout|all] [--out DIR] [--no-agents]
    python benchmarks/written_corpora.py --world agents/data/worlds/restaurant.toml \
        --corpora benchmarks/corpora/restaurant

Another world than Pharmacy World has no hand-made corpus: its agents are judged as the
report judges them (no shortcut, the goal, a leaf of the learned tree) and against the
corpus's own gold stories, translated by the corpora folder's ``gold_mapping.toml``.
Constants are chosen on ``dev``; ``heldout`` is reported, never tuned on
(``benchmarks/corpora/README.md``).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from machine_load import load_average

from agents.story_learning.evaluation import GoldClustering, evaluate
from agents.story_learning.reading import read_stories_text
from agents.story_learning.sentence_text import normalise_sentence
from agents.story_learning.written import WrittenCorpus

CORPORA = Path(__file__).resolve().parent / "corpora"
OTHER = "Other"


class UnreadableCorpus(ValueError):
    """A corpus whose stories the reader does not give back as the writer wrote them."""


@dataclass(frozen=True)
class LabelledCorpus:
    """A writer's corpus: the text a person would type, and the gold events of its sentences."""

    name: str
    text: str
    corpus: WrittenCorpus
    gold: GoldClustering
    written_sentences: int


def _normal(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


def corpus_name(path: Path) -> str:
    """A corpus by its split and folder ("dev/terse"), from its ``stories.jsonl``."""
    return f"{path.parent.parent.name}/{path.parent.name}"


def read_labelled(path: Path, without: frozenset[str] = frozenset()) -> LabelledCorpus:
    """Render ``path``'s stories as typed text, read it as the pipeline does, and carry the
    writer's labels over to the sentences the reader made. ``without``: gold events whose
    sentences are deleted first (a corpus that never tells them)."""
    stories = [json.loads(line) for line in path.read_text("utf-8").splitlines() if line.strip()]
    for story in stories:
        story["sentences"] = [s for s in story["sentences"] if s["event"] not in without]
    blocks = []
    for story in stories:
        texts = [_normal(s["text"]) for s in story["sentences"]]
        blocks.append("\n".join(texts) if story["layout"] == "lines" else " ".join(texts))
    text = "\n\n".join(blocks) + "\n"
    name = corpus_name(path)
    corpus = read_stories_text(text, name, "plain")
    if len(corpus.stories) != len(stories):
        raise UnreadableCorpus(f"{path}: {len(stories)} stories written, "
                               f"{len(corpus.stories)} read")
    events: dict[str, list[str]] = {}
    for story, read in zip(stories, corpus.stories, strict=True):
        spans, at, whole = [], 0, ""
        for sentence in story["sentences"]:
            piece = normalise_sentence(sentence["text"])  # as the reader has it
            spans.append((len(whole), len(whole) + len(piece), sentence["event"]))
            whole += piece + " "
        for sentence in read.sentences:
            piece = _normal(sentence.text)
            start = whole.find(piece, at)
            if start < 0:
                raise UnreadableCorpus(f"{path}: story {story['story']}: "
                                       f"cannot place {piece!r}")
            end, at = start + len(piece), start + len(piece)
            overlap = Counter()
            for lo, hi, event in spans:
                overlap[event] += max(0, min(hi, end) - max(lo, start))
            label = overlap.most_common(1)[0][0]
            if label != OTHER:
                events.setdefault(label, []).append(str(sentence.id))
    gold = GoldClustering(events={k: tuple(v) for k, v in events.items()}, repeated=(),
                          source=str(path))
    return LabelledCorpus(name, text, corpus, gold,
                          sum(len(s["sentences"]) for s in stories))


_PLACE = re.compile(r"^(Go To|Leave) (.+)$")


def gold_stories(path: Path) -> list[list[str]]:
    """Each story's gold events in order (``Other`` left out, and a step told in several
    sentences in a row told once: "No table was free. We waited by the door.")."""
    stories = [json.loads(line) for line in path.read_text("utf-8").splitlines()
               if line.strip()]
    out = []
    for story in stories:
        events = [s["event"] for s in story["sentences"] if s["event"] != OTHER]
        out.append([e for i, e in enumerate(events) if i == 0 or events[i - 1] != e])
    return out


def opposite_movements(learned, gold: GoldClustering, world) -> list[str]:
    """Learned events whose gold majority is a movement mapped to the opposite direction
    ("Go Home" and "Leave House" are the world's start place)."""
    titles = {name.title(): name for name in world.place_names}  # "Doctor's Office"
    home = world.rules.start
    gold_of = gold.event_of()
    wrong = []
    for event in learned.clustering.events:
        labels = Counter(gold_of.get(str(s.id), OTHER) for s in event.sentences)
        majority = labels.most_common(1)[0][0]
        found = _PLACE.match(majority) if majority != "Go Home" else None
        if majority == "Go Home":
            building, going_in = home, True
        elif majority == "Leave House":
            building, going_in = home, False
        elif found:
            building, going_in = titles.get(found.group(2)), found.group(1) == "Go To"
        else:
            continue
        opposite = f"Go {'outside' if going_in else 'inside'} {building}"
        actions = [c.action for c in learned.proposed.proposal(event.name).matched]
        if opposite in actions:
            wrong.append(f"{event.name} ({majority}) -> {opposite}")
    return wrong


def q_learning_verdicts(folder: Path, world: Path | None = None) -> dict[str, bool]:
    """Q-learning with both options (seed 0, 200,000 episodes) on the learned folder, judged
    against the hand-made corpus and mapping (Pharmacy World), or, in another world, as the
    report judges value iteration's agent."""
    import warnings

    from agents.policies import UnactableStoriesWarning, train_policy
    from agents.qlearning import QLearningConfig
    from agents.rollout import rollout
    from agents.scenario import Scenario
    from agents.story_learning.agent_check import policy_checks

    scenario = Scenario(**({} if world is None else {"world_path": world}),
                        stories_path=folder / "stories.jsonl",
                        mapping_path=folder / "mapping.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnactableStoriesWarning)
        policy = train_policy(scenario, "quixote",
                              QLearningConfig(seed=0, expected_outcomes=True, optimistic=True))
    if world is None:
        judge = Scenario()
        return {c: rollout(policy, c, judge.tree, judge.mapping).acceptable
                for c in ("C1", "C2", "C3")}
    return {c.condition: c.acceptable
            for c in policy_checks(policy, scenario.tree, scenario.mapping)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpora", type=Path, default=CORPORA)
    parser.add_argument("--split", choices=("dev", "heldout", "all"), default="dev")
    parser.add_argument("--out", type=Path, help="keep each learned folder here")
    parser.add_argument("--no-agents", action="store_true", help="skip Q-learning")
    parser.add_argument("--matcher", choices=("sentences", "vectors"), default="sentences")
    parser.add_argument("--world", type=Path, help="the world file (default: Pharmacy World)")
    parser.add_argument("--without", default="",
                        help="comma-separated gold events whose sentences are deleted from "
                             "every corpus first, e.g. 'Get Examined,Receive Prescription,"
                             "Not Receive Prescription,Go To Bank,Withdraw Money,Leave Bank'")
    args = parser.parse_args(argv)
    from agents.mapping import load_mapping
    from agents.story_learning.agent_check import exact_agent_checks
    from agents.story_learning.output_folder import write_output_folder
    from agents.story_learning.pipeline import learn_stories
    from agents.story_learning.sentence_vectors import load_sentence_encoder
    from agents.tree import TrajectoryTree
    from agents.world_file import load_world
    from agents.world_tables import compile_world

    world = load_world(args.world)
    tables = compile_world(world) if args.world is not None else None
    gold_mapping = args.corpora / "gold_mapping.toml"
    gold_mapping = (load_mapping(gold_mapping, world)
                    if args.world is not None and gold_mapping.is_file() else None)

    splits = ("dev", "heldout") if args.split == "all" else (args.split,)
    without = frozenset(e.strip() for e in args.without.split(",") if e.strip())
    paths = sorted(p for s in splits for p in (args.corpora / s).glob("*/stories.jsonl"))
    print(f"load average {load_average()}; "
          f"{len(paths)} corpora ({', '.join(splits)})"
          + (f", without {', '.join(sorted(without))}" if without else ""), flush=True)
    rows, unreadable = [], []
    encoder = load_sentence_encoder()
    with tempfile.TemporaryDirectory() as work:
        for path in paths:
            started = time.perf_counter()
            try:
                labelled = read_labelled(path, without)
            except UnreadableCorpus as error:  # reported, and the other corpora still run
                print(f"\nUNREADABLE: {error}", flush=True)
                unreadable.append(path)
                continue
            learned = learn_stories(labelled.corpus, encoder=encoder, matcher=args.matcher,
                                    world_path=args.world)
            folder = (args.out or Path(work)) / labelled.name.replace("/", "-")
            write_output_folder(learned, folder)
            scores = evaluate(learned.clustering, labelled.gold)
            stories = len(labelled.corpus.stories)
            kept = len(learned.graph.kept)
            mapped = sum(1 for e in learned.clustering.events
                         if learned.proposed.proposal(e.name).matched)
            wrong = opposite_movements(learned, labelled.gold, world)
            judge = None
            if args.world is None:
                exact = {c.condition: (c.reference_problem == "" and not c.steals)
                         for c in learned.checks}
            else:
                if gold_mapping is not None:
                    judge = (TrajectoryTree.from_stories(gold_stories(path)), gold_mapping)
                checks = (exact_agent_checks(tables, learned.tree, learned.proposed.mapping,
                                             judge) if learned.tree.n_nodes else [])
                exact = {c.condition: c.acceptable for c in checks}
                for c in checks:
                    if c.reference_problem:
                        print(f"  exact {c.condition} by the gold stories: {c.reference_problem}")
            q = {} if args.no_agents else q_learning_verdicts(folder, args.world)
            rows.append((labelled.name, scores, kept, stories, mapped,
                         len(learned.clustering.events), wrong, exact, q))
            print(f"\n{labelled.name}: {stories} stories, {labelled.written_sentences} written "
                  f"sentences, {sum(1 for _ in labelled.corpus.sentences())} read "
                  f"({time.perf_counter() - started:.0f} s)")
            c, o = scores.clusters, scores.ordering
            print(f"  B-cubed F1 {c.bcubed_f1:.3f} (P {c.bcubed_precision:.3f}, "
                  f"R {c.bcubed_recall:.3f}); ordering precision {o.precision:.3f}, "
                  f"recall {o.recall:.3f}")
            print(f"  stories kept {kept}/{stories} ({kept / stories:.0%}); events mapped "
                  f"{mapped}/{len(learned.clustering.events)}")
            for line in wrong:
                print(f"  OPPOSITE DIRECTION: {line}")
            for check in learned.checks:
                print(f"  exact {check.condition}: "
                      f"{'acceptable' if exact[check.condition] else check.reference_problem or check.problem}")
            for condition, ok in q.items():
                print(f"  Q-learning {condition}: {'acceptable' if ok else 'NOT acceptable'}")
            for warning in learned.warnings:
                print(f"  warning: {warning}")
    print("\n| corpus | B-cubed F1 | ordering precision | stories kept | events mapped | "
          "opposite moves | exact C1/C2/C3 | Q-learning C1/C2/C3 |")
    print("|---|---|---|---|---|---|---|---|")
    for name, scores, kept, stories, mapped, events, wrong, exact, q in rows:
        verdict = "/".join("yes" if exact.get(c) else "no" for c in ("C1", "C2", "C3"))
        qv = "/".join("yes" if q.get(c) else "no" for c in ("C1", "C2", "C3")) if q else "-"
        print(f"| {name} | {scores.clusters.bcubed_f1:.3f} | {scores.ordering.precision:.3f} | "
              f"{kept}/{stories} | {mapped}/{events} | {len(wrong)} | {verdict} | {qv} |")
    for path in unreadable:
        print(f"| {corpus_name(path)} | unreadable | | | | | | |")
    return 1 if unreadable else 0


if __name__ == "__main__":
    sys.exit(main())
