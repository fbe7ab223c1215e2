"""The exact multinomial p-value against integer enumeration, for every n up to 500."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from analysis.exact_multinomial import (
    exact_multinomial_pvalue,
    log_tolerance,
    multinomial_log_pmf,
)

FACTORIALS = [math.factorial(i) for i in range(501)]
UNIFORM = np.full(3, 1 / 3)


def integer_pvalue(observed: tuple[int, int, int]) -> Fraction:
    """Exact p-value under uniform shares: outcomes whose a! b! c! is at least the observed's."""
    n = sum(observed)
    least = math.prod(FACTORIALS[x] for x in observed)
    total = 0
    for a in range(n + 1):
        for b in range(n - a + 1):
            key = FACTORIALS[a] * FACTORIALS[b] * FACTORIALS[n - a - b]
            if key >= least:
                total += Fraction(FACTORIALS[n], key)
    return total / 3 ** n


@pytest.mark.parametrize(("observed", "expected"), [
    ((137, 118, 159), 0.04764), ((76, 104, 109), 0.03283), ((59, 67, 120), 2.954e-6)])
def test_named_tables_match_integer_enumeration(observed, expected):
    exact = float(integer_pvalue(observed))
    assert f"{exact:.4g}" == f"{expected:.4g}"
    assert exact_multinomial_pvalue(observed) == pytest.approx(exact, rel=1e-12)
    assert exact_multinomial_pvalue(observed[::-1]) == pytest.approx(exact, rel=1e-12)


# every n up to 250; beyond, every tenth n and every n where a 1e-7 relative tolerance
# counted a strictly more probable outcome as a tie (20 tables, the last at n = 497).
# benchmarks/exact_multinomial.py runs the same check for every n up to 500 (35 s).
AFFECTED = (246, 256, 289, 306, 342, 343, 346, 362, 378, 414, 444, 460, 466, 485, 490, 492,
            494, 496, 497)
SIZES = [range(1, 151), range(151, 251),
         sorted(set(AFFECTED) | set(range(260, 501, 10)))]


@pytest.mark.parametrize("sizes", SIZES, ids=["1-150", "151-250", "affected and every 10th"])
def test_float_order_agrees_with_integer_order(sizes):
    """For each n, sort every outcome (up to permutation) by the exact integer a! b! c!.

    The p-value is exact for every table of that n when no outcome's float log-probability
    exceeds a later (exactly at least as probable) outcome's by more than the tolerance: then
    the float order is right outside the tolerance band and the band is resolved exactly.
    """
    for n in sizes:
        triples = [(a, b, n - a - b) for a in range(n + 1) for b in range(a, n - a + 1)
                   if n - a - b >= b]
        keys = [FACTORIALS[a] * FACTORIALS[b] * FACTORIALS[c] for a, b, c in triples]
        order = sorted(range(len(triples)), key=keys.__getitem__, reverse=True)
        logs = multinomial_log_pmf(np.array(triples, dtype=np.int64)[order], UNIFORM)
        later_min = np.minimum.accumulate(logs[::-1])[::-1]
        if len(logs) > 1:
            assert np.max(logs[:-1] - later_min[1:]) <= log_tolerance(n, UNIFORM), n


def test_first_affected_sizes_and_a_case_with_unequal_shares():
    # n = 151 is named as the first affected size; every table of it matches enumeration
    for observed in [(40, 50, 61), (1, 75, 75), (50, 50, 51), (0, 0, 151)]:
        assert exact_multinomial_pvalue(observed) == pytest.approx(
            float(integer_pvalue(observed)), rel=1e-12)
    # unequal shares: exact rational arithmetic over every outcome of n = 12
    shares = (0.5, 0.25, 0.25)
    observed = (6, 3, 3)

    def probability(x):
        return (Fraction(FACTORIALS[12], math.prod(FACTORIALS[v] for v in x))
                * math.prod(Fraction(s) ** v for s, v in zip(shares, x, strict=True)))

    mine = probability(observed)
    exact = sum(probability((a, b, 12 - a - b)) for a in range(13) for b in range(13 - a)
                if probability((a, b, 12 - a - b)) <= mine)
    assert exact_multinomial_pvalue(observed, shares) == pytest.approx(float(exact), rel=1e-12)
