"""How far the sentence encoder's cosines move with torch's kernels, in float32 and float64.

Encodes the sentences of a corpus (default: the shipped free text) in a fresh process per
variant: torch's kernels for this processor (``ATEN_CPU_CAPABILITY`` unset) and its generic
ones (``default``), each in float32 (as the pipeline runs) and float64. Prints, for each
precision, the largest and the median difference between the two variants' cosines of every
pair of sentences, and each variant's encoding time, with the load average.

    python benchmarks/encoder_kernels.py [--stories FILE]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SHIPPED = Path(__file__).resolve().parents[1] / "agents" / "data" / "pharmacy_world_stories.txt"

_CHILD = """
import sys, time, numpy as np
from agents.story_learning.sentence_vectors import load_sentence_encoder
texts = [line.strip() for line in open(sys.argv[1], encoding="utf-8")
         if line.strip() and not line.startswith("#")]
encoder = load_sentence_encoder()
if sys.argv[3] == "float64":
    encoder.model._weights = {k: v.double() for k, v in encoder.model._weights.items()}
encoder.encode(texts[:8])  # warm up
start = time.perf_counter()
vectors = encoder.encode(texts)
print(time.perf_counter() - start)
np.save(sys.argv[2], vectors)
"""


def encode(stories: Path, out: Path, precision: str, kernels: str | None) -> float:
    """Encode in a fresh process; the seconds the encoding took."""
    env = dict(os.environ)
    env.pop("ATEN_CPU_CAPABILITY", None)
    if kernels:
        env["ATEN_CPU_CAPABILITY"] = kernels
    done = subprocess.run([sys.executable, "-c", _CHILD, str(stories), str(out), precision],
                          env=env, capture_output=True, text=True, check=True)
    return float(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stories", type=Path, default=SHIPPED)
    args = parser.parse_args(argv)
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"load average {load}; {args.stories}")
    with tempfile.TemporaryDirectory() as work:
        for precision in ("float32", "float64"):
            here, generic = Path(work, f"{precision}-here.npy"), Path(work, f"{precision}-gen.npy")
            seconds_here = encode(args.stories, here, precision, None)
            seconds_generic = encode(args.stories, generic, precision, "default")
            a, b = np.load(here), np.load(generic)
            gap = np.abs(a @ a.T - b @ b.T)
            print(f"{precision}: cosines apart by at most {gap.max():.2e} "
                  f"(median {np.median(gap):.2e}); encoding {seconds_here:.2f} s with this "
                  f"processor's kernels, {seconds_generic:.2f} s with the generic ones")
    return 0


if __name__ == "__main__":
    started = time.perf_counter()
    status = main()
    print(f"({time.perf_counter() - started:.0f} s in all)")
    sys.exit(status)
