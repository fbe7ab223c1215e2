"""The exact multinomial goodness-of-fit test: what the chi-square test approximates.

The p-value is the total probability, under the null shares, of every outcome (every way of
splitting the n answers among the categories) that is no more probable than the one observed:
outcomes ordered by their probability, as in the exact binomial test. For the study's three
answers the outcomes number (n + 1)(n + 2) / 2, about half a million at n = 1,000, and are
simply enumerated (vectorised), up to :data:`MAX_OUTCOMES` (n = 3,160); a larger cell has no
exact p-value (:func:`can_enumerate`), and the analysis reads its chi-square p-value.

"No more probable" is decided exactly. Log-probabilities are computed in floating point;
an outcome whose log-probability differs from the observed one's by more than
:func:`log_tolerance` (a bound on the rounding error of the sum, a few hundred units in the
last place) is ordered by the floats; the few within that band are compared exactly, as
rational numbers (the null shares are read as the exact binary fractions they are stored as).
A fixed relative tolerance such as 1e-7 would count strictly more probable outcomes as ties:
at n = 151 it already does, and it made the p-value of [137, 118, 159] 0.04793 instead of
0.04764.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

import numpy as np
from scipy.special import gammaln

from analysis.goodness_of_fit import check_observed

__all__ = [
    "MAX_OUTCOMES",
    "can_enumerate",
    "compositions",
    "exact_multinomial_pvalue",
    "log_tolerance",
    "multinomial_log_pmf",
    "outcome_count",
]

MAX_OUTCOMES = 5_000_000
"""The most outcomes :func:`exact_multinomial_pvalue` enumerates before refusing (about
120 MB of counts; for three categories, cells of up to 3,160 answers)."""

ROUNDING_ULPS = 64
"""Units in the last place of the largest term allowed per term of a log-probability."""


def outcome_count(n: int, k: int) -> int:
    """The number of ways ``n`` answers can fall into ``k`` categories."""
    return math.comb(n + k - 1, k - 1)


def can_enumerate(n: int, k: int) -> bool:
    """Whether the exact p-value of ``n`` answers over ``k`` categories is computed: at
    most :data:`MAX_OUTCOMES` outcomes. Beyond, the analysis reads the chi-square p-value,
    which at such sizes (over a thousand expected answers per category) is accurate.

    Examples
    --------
    >>> can_enumerate(3160, 3), can_enumerate(3161, 3)
    (True, False)
    """
    return outcome_count(n, k) <= MAX_OUTCOMES


def compositions(n: int, k: int) -> np.ndarray:
    """Every way of writing ``n`` as an ordered sum of ``k`` non-negative integers, one per row.

    Rows are in lexicographic order.

    Examples
    --------
    >>> compositions(2, 2).tolist()
    [[0, 2], [1, 1], [2, 0]]
    """
    if k == 1:
        return np.array([[n]], dtype=np.int64)
    if k == 2:
        first = np.arange(n + 1, dtype=np.int64)
        return np.column_stack([first, n - first])
    if k == 3:
        first = np.repeat(np.arange(n + 1, dtype=np.int64), np.arange(n + 1, 0, -1))
        # within each block of equal ``first`` the second part counts 0, 1, ..., n - first
        starts = np.cumsum(np.arange(n + 1, 0, -1)) - np.arange(n + 1, 0, -1)
        second = np.arange(first.size, dtype=np.int64) - np.repeat(starts, np.arange(n + 1, 0, -1))
        return np.column_stack([first, second, n - first - second])
    blocks = []
    for first in range(n + 1):
        rest = compositions(n - first, k - 1)
        blocks.append(np.column_stack([np.full(len(rest), first, dtype=np.int64), rest]))
    return np.concatenate(blocks)


def multinomial_log_pmf(table: np.ndarray, null: np.ndarray) -> np.ndarray:
    """Log-probabilities of outcomes (rows of ``table``, each summing to n) under ``null``."""
    n = int(table[0].sum()) if table.ndim == 2 else int(table.sum())
    log_factorials = gammaln(np.arange(n + 1) + 1.0)
    log_null = np.log(null)
    # one category at a time: gathering whole columns is faster than a (rows, k) gather,
    # and needs no threaded BLAS (which is slow on a shared machine)
    columns = np.moveaxis(table, -1, 0)
    total = log_factorials[n] - log_factorials[columns[0]] + columns[0] * log_null[0]
    for column, log_share in zip(columns[1:], log_null[1:], strict=True):
        total = total - log_factorials[column] + column * log_share
    return total


def log_tolerance(n: int, null: np.ndarray) -> float:
    """A bound on the rounding error of :func:`multinomial_log_pmf` for samples of ``n``.

    Each of the ``2k + 1`` terms is at most ``gammaln(n + 1) + n |log p|`` in size and carries
    a relative error of a few units in the last place; ``ROUNDING_ULPS`` of them per term is
    a generous bound, still about 1e-10 at n = 1,000.
    """
    scale = float(gammaln(n + 1)) + n * float(np.max(np.abs(np.log(null)))) + 1.0
    return ROUNDING_ULPS * (2 * null.size + 1) * float(np.finfo(float).eps) * scale


def _exact_ratio(outcome: Sequence[int], observed: Sequence[int],
                 null: Sequence[Fraction]) -> Fraction:
    """P(outcome) / P(observed), as an exact rational number."""
    ratio = Fraction(1)
    for x, o, p in zip(outcome, observed, null, strict=True):
        # x! / o! in the denominator, p^(x - o) in the numerator
        if x >= o:
            ratio /= math.prod(range(o + 1, x + 1))
        else:
            ratio *= math.prod(range(x + 1, o + 1))
        ratio *= p ** (x - o)
    return ratio


def exact_multinomial_pvalue(observed: Sequence[int] | np.ndarray,
                             shares: Sequence[float] | None = None) -> float:
    """Exact p-value of counts under null category ``shares`` (uniform when ``None``).

    Parameters
    ----------
    observed
        One count per category.
    shares
        The null probabilities, positive and summing to 1.

    Examples
    --------
    >>> round(exact_multinomial_pvalue([2, 0, 0]), 6)  # 3 of the 9 ordered outcomes
    0.333333
    >>> round(exact_multinomial_pvalue([137, 118, 159]), 5)
    0.04764
    """
    counts = check_observed(observed)
    n, k = int(counts.sum()), counts.size
    null = _check_shares(shares, k)
    if not can_enumerate(n, k):
        raise ValueError(f"n={n} over {k} categories has {outcome_count(n, k)} outcomes, more "
                         f"than {MAX_OUTCOMES} to enumerate; use the chi-square p-value")
    table = compositions(n, k)
    logs = multinomial_log_pmf(table, null)
    observed_log = float(multinomial_log_pmf(counts, null))
    tolerance = log_tolerance(n, null)
    included = logs < observed_log - tolerance
    near = np.flatnonzero(np.abs(logs - observed_log) <= tolerance)
    if near.size:
        exact_null = ([Fraction(1, k)] * k if shares is None
                      else [Fraction(float(p)) for p in null])
        counts_list = counts.tolist()
        for index in near.tolist():
            included[index] = _exact_ratio(table[index].tolist(), counts_list, exact_null) <= 1
    return float(min(1.0, np.exp(logs[included]).sum()))


def _check_shares(shares: Sequence[float] | None, k: int) -> np.ndarray:
    if shares is None:
        return np.full(k, 1.0 / k)
    values = np.asarray(shares, dtype=float)
    if values.shape != (k,) or np.any(values <= 0) or not math.isclose(values.sum(), 1.0,
                                                                          abs_tol=1e-9):
        raise ValueError(f"expected {k} positive null shares summing to 1, got {shares!r}")
    return values
