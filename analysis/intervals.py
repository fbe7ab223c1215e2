"""Goodman's simultaneous confidence intervals for the shares of a multinomial.

Goodman (1965): with ``A`` the upper ``alpha / k`` quantile of chi-square with one degree of
freedom, the interval for category ``i`` of ``k``, with count ``n_i`` of ``n``, is::

    (A + 2 n_i -+ sqrt(A (A + 4 n_i (n - n_i) / n))) / (2 (n + A))

All ``k`` intervals hold together with probability at least ``1 - alpha`` (asymptotically).
Each is the Wilson score interval at the Bonferroni level ``1 - alpha / k``, which is what the
tests check it against.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from analysis.goodness_of_fit import check_observed

__all__ = ["ShareInterval", "goodman_intervals"]


@dataclass(frozen=True)
class ShareInterval:
    """One category's observed share and its simultaneous confidence interval."""

    category: str
    """The category's name (e.g. ``quixote``)."""
    count: int
    """Its count."""
    share: float
    """count / n."""
    low: float
    """Lower bound of the interval."""
    high: float
    """Upper bound of the interval."""
    confidence: float
    """Simultaneous confidence level of the family of intervals."""


def goodman_intervals(observed: Sequence[int] | np.ndarray,
                      categories: Sequence[str] | None = None,
                      confidence: float = 0.95) -> tuple[ShareInterval, ...]:
    """Goodman's simultaneous intervals for every category's share.

    Parameters
    ----------
    observed
        One count per category.
    categories
        Their names (default ``"0"``, ``"1"``, ...).
    confidence
        The simultaneous confidence level, between 0 and 1.

    Examples
    --------
    >>> low_high = [(round(i.low, 3), round(i.high, 3)) for i in goodman_intervals([23, 2, 7])]
    >>> low_high[0]
    (0.507, 0.864)
    """
    counts = check_observed(observed)
    if not isinstance(confidence, float | int) or not 0 < confidence < 1:
        raise ValueError(f"confidence must be between 0 and 1, got {confidence!r}")
    names = [str(i) for i in range(counts.size)] if categories is None else list(categories)
    if len(names) != counts.size:
        raise ValueError(f"{len(names)} category names {names!r} for {counts.size} counts")
    n, k = int(counts.sum()), counts.size
    a = float(stats.chi2.isf((1 - confidence) / k, df=1))
    result = []
    for name, count in zip(names, counts.tolist(), strict=True):
        half = math.sqrt(a * (a + 4 * count * (n - count) / n))
        result.append(ShareInterval(
            category=name, count=count, share=count / n,
            low=max(0.0, (a + 2 * count - half) / (2 * (n + a))),
            high=min(1.0, (a + 2 * count + half) / (2 * (n + a))),
            confidence=float(confidence)))
    return tuple(result)
