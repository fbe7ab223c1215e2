"""The missing-information sweep over every event (value iteration and three Q-learning
seeds of 200,000 episodes each), run with --jobs 2 and with --jobs 1; prints both wall
times and the speed-up.

    python benchmarks/experiments.py [--episodes 200000] [--seeds 3]
"""

from __future__ import annotations

import argparse
import time

from agents.experiments import make_executor, run_sweep
from agents.experiments.missing import missing_event_jobs, summarize
from agents.scenario import Scenario


def timed_sweep(jobs, workers: int) -> tuple[float, list]:
    """Wall time of the whole sweep with ``workers`` local processes (start-up included)."""
    started = time.perf_counter()
    with make_executor(workers) as executor:
        results = run_sweep(jobs, executor, progress=False)
    return time.perf_counter() - started, results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200_000)
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    events = sorted(Scenario().tree.importance)
    jobs = missing_event_jobs(events, tuple(range(args.seeds)), args.episodes)
    print(f"{len(events)} removals x (value iteration + {args.seeds} seeds) = {len(jobs)} jobs")
    two, results_two = timed_sweep(jobs, 2)
    print(f"--jobs 2: {two:.1f} s")
    one, results_one = timed_sweep(jobs, 1)
    print(f"--jobs 1: {one:.1f} s")
    print(f"speed-up: {one / two:.2f}x")
    same = [r.conditions for r in results_one] == [r.conditions for r in results_two]
    stealing = [v.variant for v in summarize(results_two) if not all(v.exact.values())]
    print(f"identical results: {same}; stealing after: {', '.join(stealing)}")


if __name__ == "__main__":
    main()
