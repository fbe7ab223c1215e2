"""The exact multinomial p-value: its time at n = 1,000 (501,501 outcomes enumerated), and
the check against integer enumeration for every n up to 500 (the test suite checks every n
up to 250 and a coarser grid beyond).

    PYTHONPATH=$PWD python benchmarks/exact_multinomial.py
"""

from __future__ import annotations

import math
import time

import numpy as np

from analysis.exact_multinomial import (
    exact_multinomial_pvalue,
    log_tolerance,
    multinomial_log_pmf,
)


def time_n1000(repeats: int = 10) -> None:
    """Print the best and median time of ``repeats`` p-values at n = 1,000."""
    observed = [310, 330, 360]
    exact_multinomial_pvalue(observed)  # warm the caches
    times, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        pvalue = exact_multinomial_pvalue(observed)
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    times.sort()
    cpu.sort()
    # CPU time as well: on a shared machine the wall-clock time mostly measures the others
    print(f"exact multinomial p-value of {observed} (n = 1,000): p = {pvalue:.5g}; "
          f"wall best {times[0] * 1e3:.1f} ms, median {times[len(times) // 2] * 1e3:.1f} ms; "
          f"CPU best {cpu[0] * 1e3:.1f} ms, median {cpu[len(cpu) // 2] * 1e3:.1f} ms "
          f"over {repeats} runs")


def check_every_n(largest: int = 500) -> None:
    """For every n, the float order of outcomes must agree with the order of the integers
    a! b! c! outside the tolerance band (inside it the p-value decides exactly)."""
    factorials = [math.factorial(i) for i in range(largest + 1)]
    uniform = np.full(3, 1 / 3)
    start = time.perf_counter()
    worst = 0.0
    for n in range(1, largest + 1):
        triples = [(a, b, n - a - b) for a in range(n + 1) for b in range(a, n - a + 1)
                   if n - a - b >= b]
        keys = [factorials[a] * factorials[b] * factorials[c] for a, b, c in triples]
        order = sorted(range(len(triples)), key=keys.__getitem__, reverse=True)
        logs = multinomial_log_pmf(np.array(triples, dtype=np.int64)[order], uniform)
        if len(logs) > 1:
            later_min = np.minimum.accumulate(logs[::-1])[::-1]
            worst = max(worst, float(np.max(logs[:-1] - later_min[1:]))
                        / log_tolerance(n, uniform))
    verdict = "agrees" if worst <= 1 else "DISAGREES"
    print(f"float order vs integer enumeration, every n up to {largest}: {verdict} (largest "
          f"misorder {worst:.2g} of the tolerance; {time.perf_counter() - start:.1f} s)")


if __name__ == "__main__":
    time_n1000()
    check_every_n()
