"""Replay generation and rendering speed on this machine.

Prints: the wall time of ``quixote replays --out DIR`` from nothing (a fresh policy cache, so
both policies are trained; a fresh process, so imports and compilation count), with every
rendered output (HTML, GIF, MP4, storyboard) and with none; the time of a second run that
reuses the cached policies; and the time of one GIF (the longest replay, median of 3, a
fresh figure each time).

    python benchmarks/replay_media.py [--jobs N]

Targets (issue): the whole command within 60 s, one GIF within 3 s.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed_command(*args: str) -> float:
    """Wall seconds of one ``quixote replays`` process; raise if it fails."""
    started = time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "quixote", "replays", *args],
                            capture_output=True, text=True)
    seconds = time.perf_counter() - started
    if result.returncode != 0:
        raise RuntimeError(f"quixote replays {' '.join(args)} failed:\n{result.stderr}")
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=min(4, os.cpu_count() or 1))
    args = parser.parse_args()
    jobs = str(args.jobs)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        full = timed_command("--out", str(root / "full"), "--cache", str(root / "cache-full"),
                             "--media", "all", "--jobs", jobs)
        bare = timed_command("--out", str(root / "bare"), "--cache", str(root / "cache-bare"),
                             "--media", "none")
        reused = timed_command("--out", str(root / "again"), "--cache", str(root / "cache-full"),
                               "--media", "all", "--jobs", jobs)
        print(f"machine: {os.cpu_count()} CPUs, rendering in {jobs} processes")
        print(f"quixote replays from nothing, training + 9 replays + all outputs: {full:.1f} s "
              "(target 60 s)")
        print(f"quixote replays from nothing, training + 9 replays, no rendering: {bare:.1f} s")
        print(f"quixote replays reusing the cached policies, all outputs:        {reused:.1f} s")

        import matplotlib

        matplotlib.use("Agg")
        from replays import load_replay
        from replays.rendering import save_gif

        replays = [load_replay(path) for path in sorted((root / "full").glob("*.json"))
                   if path.name != "manifest.json"]
        longest = max(replays, key=lambda replay: len(replay["steps"]))
        name = f"{longest['metadata']['agent']}-{longest['metadata']['condition']}"
        times = []
        for _ in range(3):
            started = time.perf_counter()
            save_gif(longest, root / "one.gif")
            times.append(time.perf_counter() - started)
        print(f"one GIF ({name}, {len(longest['steps']) + 1} frames), median of 3: "
              f"{statistics.median(times):.2f} s (target 3 s)")


if __name__ == "__main__":
    main()
