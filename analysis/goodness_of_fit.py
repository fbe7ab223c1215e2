"""The paper's test: chi-square goodness of fit of answer counts against the uniform
distribution (scipy's ``chisquare``), and its effect size, Cohen's w.

The paper's null hypothesis is that the three answers (Quixote, the other agent, both) are
equally likely. :func:`chisquare_uniform` tests one set of counts and returns an immutable
:class:`ChiSquareResult`; :func:`uniform_chisquare` is the same test on many sets of counts
at once, which the power simulation uses, so both run the same code.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd
from scipy import stats

__all__ = [
    "MIN_EXPECTED_COUNT",
    "ChiSquareResult",
    "check_observed",
    "chisquare_is_doubtful",
    "chisquare_uniform",
    "cohens_w",
    "uniform_chisquare",
]

MIN_EXPECTED_COUNT = 5.0
"""Below this expected count per category the chi-square approximation is doubtful."""


def chisquare_is_doubtful(n: int | np.ndarray, categories: int) -> bool | np.ndarray:
    """Whether ``n`` answers over ``categories`` expect fewer than :data:`MIN_EXPECTED_COUNT`
    per category (elementwise for an array of sizes). There the analysis reads the exact multinomial p-value instead of the
    chi-square one: the report (:attr:`analysis.family_of_tests.ChoiceTest.uniform_pvalue`)
    and the power plan (:mod:`analysis.uniform_pvalue`) both ask this function, so a plan is
    made for the test the report runs. For the study's three answers: below 15 answers.

    Examples
    --------
    >>> chisquare_is_doubtful(14, 3), chisquare_is_doubtful(15, 3)
    (True, False)
    """
    return n / categories < MIN_EXPECTED_COUNT


@dataclass(frozen=True)
class ChiSquareResult:
    """A chi-square goodness-of-fit test against uniform."""

    statistic: float
    """Pearson's chi-square statistic."""
    pvalue: float
    """Upper-tail probability of the statistic under the chi-square distribution."""
    dof: int
    """Degrees of freedom: categories - 1."""
    n: int
    """Total count."""
    observed: tuple[int, ...]
    """The counts tested."""
    expected: tuple[float, ...]
    """The counts expected under the uniform null (n / categories each)."""

    def to_frame(self) -> pd.DataFrame:
        """This result as a one-row DataFrame."""
        return pd.DataFrame([asdict(self)])


def check_observed(observed: Sequence[int] | np.ndarray) -> np.ndarray:
    """Counts as an ``int64`` array, or ``ValueError``/``TypeError`` quoting the bad input."""
    if isinstance(observed, str | bytes) or not hasattr(observed, "__len__"):
        raise TypeError(f"expected a sequence of counts, got {observed!r}")
    values = np.asarray(observed)
    if values.ndim != 1 or values.size < 2:
        raise ValueError(f"expected at least two category counts, got {observed!r}")
    if values.dtype.kind not in "iuf" or not np.all(np.isfinite(values)):
        raise TypeError(f"expected whole-number counts, got {observed!r}")
    if np.any(values < 0) or np.any(values != np.round(values)):
        raise ValueError(f"expected non-negative whole-number counts, got {observed!r}")
    if values.sum() == 0:
        raise ValueError(f"expected at least one answer, got counts {observed!r}")
    return values.astype(np.int64)


def uniform_chisquare(observed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Chi-square statistics and p-values against uniform along the last axis.

    No checks and no warnings: the vectorised core of :func:`chisquare_uniform`, for
    simulations. Returns ``(statistic, pvalue)`` arrays shaped like ``observed[..., 0]``.
    """
    result = stats.chisquare(np.asarray(observed, dtype=float), axis=-1)
    return np.asarray(result.statistic), np.asarray(result.pvalue)


def chisquare_uniform(observed: Sequence[int] | np.ndarray) -> ChiSquareResult:
    """Test counts against the uniform distribution, warning when an expected count is < 5.

    Parameters
    ----------
    observed
        One count per category, e.g. (Quixote, other, both).

    Returns
    -------
    ChiSquareResult

    Examples
    --------
    >>> result = chisquare_uniform([23, 2, 7])
    >>> round(result.statistic, 4), f"{result.pvalue:.3g}", result.dof
    (22.5625, '1.26e-05', 2)
    """
    counts = check_observed(observed)
    n, k = int(counts.sum()), counts.size
    expected = n / k
    if chisquare_is_doubtful(n, k):
        warnings.warn(f"expected count {expected:.3g} per category (n={n}, counts "
                      f"{tuple(int(c) for c in counts)}) is under {MIN_EXPECTED_COUNT:g}: the "
                      "chi-square p-value is unreliable; prefer the exact multinomial p-value",
                      stacklevel=2)
    statistic, pvalue = uniform_chisquare(counts)
    return ChiSquareResult(statistic=float(statistic), pvalue=float(pvalue), dof=k - 1, n=n,
                           observed=tuple(int(c) for c in counts),
                           expected=tuple(float(expected) for _ in range(k)))


def cohens_w(observed: Sequence[int] | np.ndarray) -> float:
    """Cohen's w of counts against uniform: sqrt(sum((p_obs - p0)^2 / p0)).

    Cohen's benchmarks: 0.1 small, 0.3 medium, 0.5 large.

    Examples
    --------
    >>> round(cohens_w([10, 0, 0]), 4)
    1.4142
    """
    counts = check_observed(observed)
    shares = counts / counts.sum()
    null = 1.0 / counts.size
    return math.sqrt(float(np.sum((shares - null) ** 2 / null)))
