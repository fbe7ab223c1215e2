"""The shipped free text learned and trained on this machine's kernels and on another
processor's (``benchmarks/reproducible.py``'s ``elsewhere`` variant: Sandybridge's OpenBLAS
kernels, generic numba, torch without AVX, one thread) gives the same files and Q-table, byte
for byte."""

from __future__ import annotations

import platform
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

BENCHMARK = Path(__file__).resolve().parents[1] / "benchmarks" / "reproducible.py"


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"),
                    reason="the variants name x86-64 kernels")
def test_the_learned_folder_and_the_q_table_are_the_same_on_other_kernels():
    done = subprocess.run([sys.executable, str(BENCHMARK), "--episodes", "20000",
                           "--variants", "default,elsewhere"],
                          capture_output=True, text=True, timeout=900, check=False)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "identical in all 2 variants" in done.stdout
    assert done.stdout.count("policy/q.npy") == 2 and done.stdout.count("mapping.toml") == 2
