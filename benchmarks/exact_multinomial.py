"""Time the exact multinomial p-value at n = 1,000 (501,501 outcomes enumerated).

    PYTHONPATH=$PWD python benchmarks/exact_multinomial.py
"""

from __future__ import annotations

import time

from analysis.exact_multinomial import exact_multinomial_pvalue


def main(repeats: int = 10) -> None:
    """Print the best and median time of ``repeats`` p-values at n = 1,000."""
    observed = [310, 330, 360]
    exact_multinomial_pvalue(observed)  # warm the caches
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        pvalue = exact_multinomial_pvalue(observed)
        times.append(time.perf_counter() - start)
    times.sort()
    print(f"exact multinomial p-value of {observed} (n = 1,000): p = {pvalue:.5g}; "
          f"best {times[0] * 1e3:.1f} ms, median {times[len(times) // 2] * 1e3:.1f} ms "
          f"over {repeats} runs")


if __name__ == "__main__":
    main()
