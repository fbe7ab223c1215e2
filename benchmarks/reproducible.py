"""Same stories, same seed, same agent: the learned folder and the Q-table on other kernels.

Runs ``quixote stories learn`` on a corpus (default: the shipped free text) and ``quixote
train --agent quixote`` on the folder it writes, each as a fresh process, once per variant of
the environment that changes which compiled code does the arithmetic:

- ``default``: the machine as it is;
- ``numba-generic``: ``NUMBA_CPU_NAME=generic`` (Q-learning and value iteration compiled
  for no particular processor, with a cache of its own: each variant that names numba's
  processor compiles afresh, the others use the machine's compiled loops);
- ``aten-default``: ``ATEN_CPU_CAPABILITY=default`` (torch's kernels without AVX);
- ``one-thread`` / ``two-threads``: every thread pool (OpenMP, OpenBLAS, MKL, numba) at 1 or 2;
- ``blas-prescott`` / ``blas-sandybridge``: ``OPENBLAS_CORETYPE`` set to an older processor,
  so numpy's matrix products run the kernels another machine would run;
- ``elsewhere``: all of these at once (Sandybridge's kernels, generic numba, torch without
  AVX, one thread).

Prints the SHA-256 of every file of the learned folder and of the Q-table per variant, then
``identical`` or each file that differs, and exits 1 when any does.

    python benchmarks/reproducible.py [--stories FILE] [--episodes N] [--variants a,b,...]
"""

from __future__ import annotations

import argparse
import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from machine_load import load_average

SHIPPED = Path(__file__).resolve().parents[1] / "agents" / "data" / "pharmacy_world_stories.txt"
_POOLS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
VARIANTS: dict[str, dict[str, str]] = {
    "default": {},
    "numba-generic": {"NUMBA_CPU_NAME": "generic"},
    "aten-default": {"ATEN_CPU_CAPABILITY": "default"},
    "one-thread": dict.fromkeys(_POOLS, "1"),
    "two-threads": dict.fromkeys(_POOLS, "2"),
    "blas-prescott": {"OPENBLAS_CORETYPE": "Prescott"},
    "blas-sandybridge": {"OPENBLAS_CORETYPE": "Sandybridge"},
    "elsewhere": {"OPENBLAS_CORETYPE": "Sandybridge", "NUMBA_CPU_NAME": "generic",
                  "ATEN_CPU_CAPABILITY": "default", **dict.fromkeys(_POOLS, "1")},
}
"""Each variant's environment, added to this process's."""


def sha256(path: Path) -> str:
    """The file's SHA-256, hex."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def run_variant(name: str, stories: Path, episodes: int, work: Path) -> dict[str, str]:
    """Learn and train under variant ``name``; file name -> SHA-256."""
    folder = work / name
    env = {**os.environ, **VARIANTS[name]}
    if "NUMBA_CPU_NAME" in VARIANTS[name]:  # compiled for another processor, kept apart
        env["NUMBA_CACHE_DIR"] = str(folder / "numba-cache")
    quixote = [sys.executable, "-m", "quixote"]
    learned, policy = folder / "learned", folder / "policy"
    for command in (
        [*quixote, "stories", "learn", str(stories), "--out", str(learned)],
        [*quixote, "train", "--agent", "quixote", "--stories", str(learned / "stories.jsonl"),
         "--mapping", str(learned / "mapping.toml"), "--episodes", str(episodes),
         "--out", str(policy)],
    ):
        done = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise SystemExit(f"{name}: {' '.join(command[2:4])} failed:\n{done.stderr[-2000:]}")
    hashes = {f"learned/{p.name}": sha256(p) for p in sorted(learned.iterdir()) if p.is_file()}
    hashes["policy/q.npy"] = sha256(policy / "q.npy")
    return hashes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stories", type=Path, default=SHIPPED)
    parser.add_argument("--episodes", type=int, default=200_000)
    parser.add_argument("--variants", default=",".join(VARIANTS),
                        help=f"comma-separated, of {', '.join(VARIANTS)}")
    args = parser.parse_args(argv)
    names = [v.strip() for v in args.variants.split(",") if v.strip()]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown or not names:
        parser.error(f"unknown variant(s) {unknown}; expected some of {', '.join(VARIANTS)}")
    print(f"load average {load_average()}; {args.stories}, "
          f"{args.episodes:,} episodes", flush=True)
    with tempfile.TemporaryDirectory() as work:
        results = {}
        for name in names:
            results[name] = run_variant(name, args.stories, args.episodes, Path(work))
            print(f"\n{name} ({' '.join(f'{k}={v}' for k, v in VARIANTS[name].items()) or 'as is'})")
            for file, digest in results[name].items():
                print(f"  {digest}  {file}")
    first = names[0]
    differ = [(name, file) for name in names[1:] for file in results[first]
              if results[name].get(file) != results[first][file]]
    print()
    if not differ:
        print(f"identical in all {len(names)} variants")
        return 0
    for name, file in differ:
        print(f"DIFFERS: {file} under {name} (against {first})")
    return 1


if __name__ == "__main__":
    sys.exit(main())
