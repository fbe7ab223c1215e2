"""The exact multinomial goodness-of-fit test: what the chi-square test approximates.

The p-value is the total probability, under the null shares, of every outcome (every way of
splitting the n answers among the categories) that is no more probable than the one observed:
outcomes ordered by their probability, as in the exact binomial test. For the study's three
answers the outcomes number (n + 1)(n + 2) / 2, a few thousand at most, so they are simply
enumerated.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.special import gammaln

from analysis.goodness_of_fit import check_observed

__all__ = ["MAX_OUTCOMES", "compositions", "exact_multinomial_pvalue"]

MAX_OUTCOMES = 5_000_000
"""The most outcomes :func:`exact_multinomial_pvalue` enumerates before refusing."""

RELATIVE_TOLERANCE = 1e-7
"""Outcomes this close in probability to the observed one count as equally probable."""


def compositions(n: int, k: int) -> np.ndarray:
    """Every way of writing ``n`` as an ordered sum of ``k`` non-negative integers, one per row.

    Examples
    --------
    >>> compositions(2, 2).tolist()
    [[0, 2], [1, 1], [2, 0]]
    """
    if k == 1:
        return np.array([[n]], dtype=np.int64)
    blocks = []
    for first in range(n + 1):
        rest = compositions(n - first, k - 1)
        blocks.append(np.column_stack([np.full(len(rest), first, dtype=np.int64), rest]))
    return np.concatenate(blocks)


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
    """
    counts = check_observed(observed)
    n, k = int(counts.sum()), counts.size
    null = _check_shares(shares, k)
    outcomes = math.comb(n + k - 1, k - 1)
    if outcomes > MAX_OUTCOMES:
        raise ValueError(f"n={n} over {k} categories has {outcomes} outcomes, more than "
                         f"{MAX_OUTCOMES} to enumerate; use the chi-square p-value")
    table = compositions(n, k)
    log_null = np.log(null)

    def log_pmf(x: np.ndarray) -> np.ndarray:
        return gammaln(n + 1) - gammaln(x + 1).sum(axis=-1) + (x * log_null).sum(axis=-1)

    threshold = log_pmf(counts) + math.log1p(RELATIVE_TOLERANCE)
    logs = log_pmf(table)
    return float(min(1.0, np.exp(logs[logs <= threshold]).sum()))


def _check_shares(shares: Sequence[float] | None, k: int) -> np.ndarray:
    if shares is None:
        return np.full(k, 1.0 / k)
    values = np.asarray(shares, dtype=float)
    if values.shape != (k,) or np.any(values <= 0) or not math.isclose(values.sum(), 1.0,
                                                                          abs_tol=1e-9):
        raise ValueError(f"expected {k} positive null shares summing to 1, got {shares!r}")
    return values
