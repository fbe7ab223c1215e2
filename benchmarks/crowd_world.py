"""A crowd corpus in the numbered format, learned in a world of its own, through to the agents.

The public crowd corpora with gold clusterings (mohinithakkar/Apprentice, ``data/``) are kept
in a scratch folder and never shipped; this benchmark takes one from the command line:

    python benchmarks/crowd_world.py --stories DIR/restaurant/stories-backup.txt \
        --gold DIR/restaurant/restaurantGold.txt --world agents/data/worlds/fast_food.toml

It runs ``quixote stories learn`` on the stories in the world (``learn_stories``, the
output folder written) and prints: B-cubed F1 of the learned events against the gold file
(when one is given and readable), ordering precision, stories kept, events mapped, movement
events mapped to the opposite direction (by the gold event most of an event's sentences are
in: going home mapped to leaving home, going into a place to going out of one, leaving a
place to going into one), the exact solver's agent and Q-learning's
(``--expected-outcomes --optimistic``, seed 0, 200,000 episodes) per condition, judged as
the report judges the agents of a world without a hand-made corpus (no shortcut, the goal, a
leaf of the learned tree), and whether value iteration's baseline takes a shortcut in every
condition. The load average is printed first: the machine may be shared.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
import warnings
from collections import Counter
from pathlib import Path

from machine_load import load_average
from written_corpora import q_learning_verdicts

from agents.policies import UnactableStoriesWarning, train_policy
from agents.rollout import rollout
from agents.scenario import Scenario
from agents.story_learning.evaluation import GoldClustering, evaluate, read_gold
from agents.story_learning.output_folder import write_output_folder
from agents.story_learning.pipeline import learn_stories
from agents.story_learning.reading import StoryFormatError, read_stories
from agents.story_learning.sentence_vectors import load_sentence_encoder
from agents.world_file import load_world

CONDITIONS = ("C1", "C2", "C3")
_INTO = re.compile(r"\b(?:to|into|inside|enter)\b")
_OUT = re.compile(r"\b(?:leave|away|off)\b")


def opposite_moves(learned, gold: GoldClustering, world) -> list[str]:
    """Learned events mapped to the opposite of the movement most of their gold sentences
    tell, read from the gold event's label: going home (a label naming home) mapped to
    leaving home, going into a place (a label with "to", "into", "inside" or "enter") to
    going out of one, or leaving a place (with "leave", "away" or "off") to going into one
    other than home."""
    gold_of = gold.event_of()
    home = world.rules.start
    wrong = []
    for event in learned.clustering.events:
        labels = Counter(gold_of.get(str(s.id), "") for s in event.sentences)
        majority = labels.most_common(1)[0][0]
        if "home" in majority:
            opposite = {f"Go outside {home}"}
        elif _INTO.search(majority):
            opposite = {f"Go outside {p}" for p in world.place_names}
        elif _OUT.search(majority):
            opposite = {f"Go inside {p}" for p in world.place_names if p != home}
        else:
            continue
        wrong += [f"{event.name} ({majority}) -> {c.action}"
                  for c in learned.proposed.proposal(event.name).matched
                  if c.action in opposite]
    return wrong


def baseline_shortcuts(folder: Path, world_path: Path) -> dict[str, str]:
    """Value iteration's baseline in each condition: its first shortcut, or ''."""
    scenario = Scenario(world_path=world_path, stories_path=folder / "stories.jsonl",
                        mapping_path=folder / "mapping.toml")
    world = scenario.world.world
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnactableStoriesWarning)
        baseline = train_policy(scenario, "baseline", solver="exact")
    found = {}
    for condition in CONDITIONS:
        result = rollout(baseline, condition, scenario.tree, scenario.mapping)
        found[condition] = next((s.label for s in result.steps
                                 if s.action in world.shortcut_actions), "")
    return found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stories", type=Path, required=True,
                        help="the corpus's stories (numbered format, or any the reader reads)")
    parser.add_argument("--gold", type=Path, help="its gold clustering, if it has one")
    parser.add_argument("--world", type=Path, required=True, help="the world file")
    parser.add_argument("--out", type=Path, help="keep the learned folder here")
    parser.add_argument("--no-agents", action="store_true", help="skip Q-learning")
    args = parser.parse_args(argv)
    print(f"load average {load_average()}; {args.stories} in {args.world}", flush=True)
    world = load_world(args.world)
    started = time.perf_counter()
    corpus = read_stories(args.stories)
    learned = learn_stories(corpus, encoder=load_sentence_encoder(), world_path=args.world)
    with tempfile.TemporaryDirectory() as work:
        folder = args.out or Path(work) / "learned"
        write_output_folder(learned, folder)
        print(f"learned in {time.perf_counter() - started:.0f} s", flush=True)
        gold = None
        if args.gold is not None:
            try:
                gold = read_gold(args.gold)
            except (OSError, StoryFormatError) as error:
                print(f"the gold file is not read: {error}")
        stories, kept = len(corpus.stories), len(learned.graph.kept)
        events = learned.clustering.events
        mapped = sum(1 for e in events if learned.proposed.proposal(e.name).matched)
        exact = {c.condition: c.acceptable for c in learned.checks}
        q = {} if args.no_agents else q_learning_verdicts(folder, args.world)
        shortcuts = baseline_shortcuts(folder, args.world)
        wrong = opposite_moves(learned, gold, world) if gold is not None else []
        print(f"\n{stories} stories, {corpus.sentence_count} sentences; "
              f"{len(events)} events, {len(learned.graph.joined)} stories joined")
        if gold is not None:
            scores = evaluate(learned.clustering, gold)
            c, o = scores.clusters, scores.ordering
            print(f"  B-cubed F1 {c.bcubed_f1:.3f} (P {c.bcubed_precision:.3f}, "
                  f"R {c.bcubed_recall:.3f}); ordering precision {o.precision:.3f}, "
                  f"recall {o.recall:.3f}")
        print(f"  stories kept {kept}/{stories}; events mapped {mapped}/{len(events)}")
        for line in wrong:
            print(f"  OPPOSITE DIRECTION: {line}")
        for check in learned.checks:
            print(f"  exact {check.condition}: "
                  f"{'acceptable' if check.acceptable else check.problem}: "
                  + " > ".join(check.errand))
        for condition, ok in q.items():
            print(f"  Q-learning {condition}: {'acceptable' if ok else 'NOT acceptable'}")
        for condition, label in shortcuts.items():
            print(f"  baseline {condition}: {label or 'takes no shortcut'}")
        for warning in learned.warnings:
            print(f"  warning: {warning}")

        def verdict(found: dict) -> str:
            return "/".join("yes" if found.get(c) else "no" for c in CONDITIONS) if found else "-"

        print("\n| corpus | B-cubed F1 | ordering precision | stories kept | events mapped | "
              "opposite moves | exact C1/C2/C3 | Q-learning C1/C2/C3 | baseline shortcut "
              "C1/C2/C3 |")
        print("|---|---|---|---|---|---|---|---|---|")
        f1 = f"{scores.clusters.bcubed_f1:.3f}" if gold is not None else "-"
        order = f"{scores.ordering.precision:.3f}" if gold is not None else "-"
        print(f"| {args.stories.parent.name} | {f1} | {order} | {kept}/{stories} | "
              f"{mapped}/{len(events)} | {len(wrong) if gold is not None else '-'} | "
              f"{verdict(exact)} | {verdict(q)} | {verdict(shortcuts)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
