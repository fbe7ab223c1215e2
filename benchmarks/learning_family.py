"""Does Q-learning find the optimum beyond the shipped corpus? The learning family, measured.

For each member of ``tests/data/learning_family/family.toml`` (corpora and maps: bank first
with a near tie, no interleaving, one interleaving story, moved buildings, walls, and the
shipped scenario), for each agent (Quixote and the locality agent) and each learner setting,
trains ``--seeds`` Q-learning seeds and counts those whose greedy actions are optimal (value
iteration) along the C1-C3 rollouts. Prints one row per member x agent x setting, then the
totals.

    python benchmarks/learning_family.py [--seeds 5] [--agents quixote,locality]
    python benchmarks/learning_family.py --seeds 20 --agents quixote --members shipped
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from agents.experiments.family import learning_agrees, load_family
from agents.policies import train_policy
from agents.qlearning import QLearningConfig
from agents.solver import solve_exactly

FAMILY = Path(__file__).resolve().parent.parent / "tests" / "data" / "learning_family"
SETTINGS = {
    "paper (random ties)": {},
    "expected outcomes + optimistic": {"expected_outcomes": True, "optimistic": True},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--agents", default="quixote,locality")
    parser.add_argument("--members", default=None,
                        help="comma-separated member names (default: all)")
    parser.add_argument("--settings", default=",".join(SETTINGS),
                        help="comma-separated names of " + ", ".join(SETTINGS))
    args = parser.parse_args()
    agents = args.agents.split(",")
    settings = args.settings.split(",")
    totals = {name: [0, 0] for name in settings}
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as work:
        only = args.members.split(",") if args.members else None
        family = load_family(FAMILY / "family.toml", work, only=only)
        print(f"{'member':<24} {'agent':<9} {'learner':<31} optimal seeds")
        for member in family:
            for agent in agents:
                mdp = member.scenario.mdp_for(agent)
                solution = solve_exactly(mdp)
                for name in settings:
                    good = []
                    for seed in range(args.seeds):
                        config = QLearningConfig(seed=seed, **SETTINGS[name])
                        policy = train_policy(member.scenario, agent, config)
                        good.append(learning_agrees(policy, solution))
                    totals[name][0] += sum(good)
                    totals[name][1] += len(good)
                    failed = [s for s, ok in enumerate(good) if not ok]
                    print(f"{member.name:<24} {agent:<9} {name:<31} {sum(good)} of {len(good)}"
                          + (f" (not: seeds {failed})" if failed else ""), flush=True)
    for name, (good, runs) in totals.items():
        print(f"total, {name}: {good} of {runs} runs optimal along C1-C3")
    print(f"({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
