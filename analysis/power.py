"""Planning a study: how many answers (and participants) give the paper's test enough power.

For assumed answer shares (Quixote, other, both) and a number ``n`` of answers in one
comparison x condition cell, the power is estimated by simulation: draw ``simulations``
multinomial samples of size ``n`` from the shares, run the chi-square test against uniform
on each (the same code as the analysis, :func:`analysis.goodness_of_fit.uniform_chisquare`)
and count how often p < alpha. :func:`required_answers` scans ``n`` upwards until the power
reaches the target.

By default the shares are the paper's observed ones, cell by cell. Answers translate into
participants under the paper's design: each participant answers each condition once, against
the baseline or the human agent with equal chance, so a cell of ``n`` answers needs about
``2 n`` participants who answer every condition (more when some stop early: divide by the
completion rate, answers per participant / 3; the paper's was 2.4 / 3 = 0.8).

Below 15 answers per cell the expected count under the null is under 5, where the analysis
warns that the chi-square p-value is unreliable; a plan that lands there is better checked
with the exact multinomial p-value, or given a few more participants.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from tqdm import tqdm

from analysis.answers_schema import CHOICES, COMPARISONS, CONDITIONS
from analysis.goodness_of_fit import uniform_chisquare
from analysis.tables import check_counts

__all__ = [
    "SampleSize",
    "participants_needed",
    "paper_shares",
    "required_answers",
    "simulated_power",
]


@dataclass(frozen=True)
class SampleSize:
    """The answers one cell needs for the target power, with the power curve scanned."""

    shares: tuple[float, ...]
    """Assumed shares of the Quixote, other and both answers."""
    alpha: float
    """Significance level of each test."""
    target_power: float
    """The power wanted."""
    simulations: int
    """Simulated studies per ``n``."""
    seed: int
    """Seed of the random generator."""
    answers: int | None
    """The smallest ``n`` whose simulated power reached the target; ``None`` if none did."""
    power: float | None
    """The simulated power at that ``n``."""
    curve: tuple[tuple[int, float], ...]
    """Every ``(n, power)`` scanned."""


def _check_shares(shares: Sequence[float]) -> np.ndarray:
    values = np.asarray(shares, dtype=float)
    if values.ndim != 1 or values.size < 2 or np.any(values < 0) or not math.isclose(
            values.sum(), 1.0, abs_tol=1e-6):
        raise ValueError(f"expected non-negative answer shares summing to 1, got {shares!r}")
    return values / values.sum()


def _check_probability(name: str, value: float) -> float:
    if not isinstance(value, float | int) or not 0 < value < 1:
        raise ValueError(f"{name} must be between 0 and 1, got {value!r}")
    return float(value)


def simulated_power(shares: Sequence[float], n: int, simulations: int = 2000,
                    alpha: float = 0.05, rng: np.random.Generator | int | None = 0) -> float:
    """Share of ``simulations`` studies with ``n`` answers whose chi-square test has p < alpha.

    Examples
    --------
    >>> simulated_power([0.72, 0.06, 0.22], n=32, simulations=500, rng=1) > 0.95
    True
    """
    probabilities = _check_shares(shares)
    if not isinstance(n, int) or n < 1:
        raise ValueError(f"n must be a positive whole number of answers, got {n!r}")
    if not isinstance(simulations, int) or simulations < 1:
        raise ValueError(f"simulations must be a positive whole number, got {simulations!r}")
    alpha = _check_probability("alpha", alpha)
    generator = np.random.default_rng(rng)
    samples = generator.multinomial(n, probabilities, size=simulations)
    _, pvalues = uniform_chisquare(samples)
    return float(np.mean(pvalues < alpha))


def required_answers(shares: Sequence[float], target_power: float = 0.8, alpha: float = 0.05,
                     simulations: int = 2000, seed: int = 0, min_n: int = 3,
                     max_n: int = 500, progress: bool = False) -> SampleSize:
    """Scan ``n = min_n, ..., max_n`` for the first whose simulated power reaches the target.

    The same seed gives the same answer. The simulated power has a standard error of about
    sqrt(p (1 - p) / simulations), 0.009 at p = 0.8 and 2000 simulations.

    Examples
    --------
    >>> result = required_answers([0.72, 0.06, 0.22], simulations=500)
    >>> 5 < result.answers < 20
    True
    """
    _check_shares(shares)
    target_power = _check_probability("target_power", target_power)
    if not isinstance(min_n, int) or not isinstance(max_n, int) or not 1 <= min_n <= max_n:
        raise ValueError(f"expected 1 <= min_n <= max_n, got min_n={min_n!r}, max_n={max_n!r}")
    generator = np.random.default_rng(seed)
    curve = []
    found: tuple[int, float] | None = None
    for n in tqdm(range(min_n, max_n + 1), desc="power", unit="n",
                  disable=None if progress else True,
                  leave=False):
        power = simulated_power(shares, n, simulations, alpha, generator)
        curve.append((n, power))
        if power >= target_power:
            found = (n, power)
            break
    return SampleSize(shares=tuple(float(s) for s in shares), alpha=float(alpha),
                      target_power=target_power, simulations=simulations, seed=seed,
                      answers=None if found is None else found[0],
                      power=None if found is None else found[1], curve=tuple(curve))


def paper_shares(counts: pd.DataFrame) -> pd.DataFrame:
    """Observed answer shares per comparison and condition (columns comparison, condition,
    quixote, other, both), e.g. of :func:`analysis.paper.paper_counts`."""
    counts = check_counts(counts)
    wide = counts.pivot_table(index=["comparison", "condition"], columns="choice",
                              values="count", aggfunc="sum")
    wide = wide.reindex(index=pd.MultiIndex.from_product([COMPARISONS, CONDITIONS]),
                        columns=list(CHOICES))
    totals = wide.sum(axis=1)
    shares = wide[totals > 0].div(totals[totals > 0], axis=0)
    shares.index.names = ["comparison", "condition"]
    shares.columns.name = None
    return shares.reset_index()


def participants_needed(answers_per_cell: int, completion: float = 1.0) -> int:
    """Participants needed for ``answers_per_cell`` answers in every cell (see module
    docstring); ``completion`` is the share of the three conditions a participant answers.

    Examples
    --------
    >>> participants_needed(40, completion=0.8)
    100
    """
    if not isinstance(completion, float | int) or not 0 < completion <= 1:
        raise ValueError(f"completion must be in (0, 1], got {completion!r}")
    return math.ceil(len(COMPARISONS) * answers_per_cell / completion - 1e-9)
