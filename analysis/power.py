"""Planning a study: how many answers (and participants) make every claim of the study hold.

For assumed answer shares (Quixote, other, both) and ``n`` answers in one comparison x
condition cell, the power of a test is the probability that it rejects. Where cheap (``n``
up to ``exact_up_to``, default 400) it is computed exactly, by summing the multinomial
probability of every outcome the test rejects; beyond, by simulation. Three tests can be
planned for:

- ``uniform`` (the default): the test against uniform that the report reads at that size
  (the claim "the answers are skewed"): the exact multinomial p-value below 15 answers,
  where the chi-square approximation is doubtful, and the paper's chi-square p-value from
  15 (:mod:`analysis.uniform_pvalue`; the report and the plan read the same threshold). A
  plan made for the chi-square alone would overstate the power of small cells: with
  shares 0.8/0.1/0.1 the chi-square rejects 10 answers with probability 0.879, the exact
  test the report reads with probability 0.739;
- ``chisquare``: the chi-square p-value at every size, as the paper read it;
- ``decisive``: the exact binomial test among the decisive answers, counted only when it
  rejects in the direction of the assumed shares (the claim "Quixote is judged more
  humanlike than ..." or "less ...").

Power curves of discrete tests zigzag: power at ``n + 1`` can be lower than at ``n``. The
plan is therefore the smallest ``n`` *from which* the power stays at or above the target
for every size up to ``max_n``, not the first ``n`` that touches it.

A study makes several claims at once (the paper: six). With Holm's correction over the
family, and the family's joint outcome, :func:`plan_study` reports per cell the size at
the Holm level ``alpha / m`` (Holm's first step; enough for every later step), and at the
plan's common size the simulated probability that each claim holds after Holm's
correction and that *every* claim holds.

Shares: the paper's observed shares overstate the effect a new study should expect
(significant published effects are selected for being large), so the default is
conservative: the paper's shares moved part of the way back towards uniform
(``shrink_towards_uniform`` in ``analysis/data/analysis.toml``, default 0.5, which halves
Cohen's w). The paper's own shares are an option.

Answers translate into participants under the paper's design: each participant answers
each condition once, against one of the comparison agents with equal chance, so a cell of
``n`` answers needs about ``(number of comparison agents) x n`` participants who answer
every condition (divide by the completion rate, answers per participant / 3, when some
stop early; the paper's was 2.4 / 3 = 0.8).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats
from scipy.special import gammaln

from analysis.answers_schema import CHOICES, COMPARISONS, CONDITIONS
from analysis.exact_multinomial import compositions
from analysis.family_of_tests import holm_adjusted
from analysis.goodness_of_fit import uniform_chisquare
from analysis.tables import check_counts
from analysis.uniform_pvalue import read_uniform_pvalues

__all__ = [
    "TESTS",
    "CellPlan",
    "SampleSize",
    "StudyPlan",
    "cell_power",
    "conservative_shares",
    "paper_shares",
    "participants_needed",
    "plan_study",
    "required_answers",
    "simulated_power",
]

TESTS = ("uniform", "chisquare", "decisive")
"""The tests a plan can be made for (see the module docstring)."""


@dataclass(frozen=True)
class SampleSize:
    """The answers one cell needs for the target power, with the power curve scanned."""

    shares: tuple[float, ...]
    """Assumed shares of the Quixote, other and both answers."""
    alpha: float
    """Significance level of the test."""
    target_power: float
    """The power wanted."""
    test: str
    """``uniform``, ``chisquare`` or ``decisive``."""
    answers: int | None
    """The smallest ``n`` from which the power stays at or above the target up to
    ``max_n``; ``None`` if there is none."""
    power: float | None
    """The power at that ``n``."""
    curve: tuple[tuple[int, float], ...]
    """Every ``(n, power)`` computed."""
    exact_up_to: int
    """Sizes up to this were computed exactly, larger ones by simulation."""


@dataclass(frozen=True)
class CellPlan:
    """One claim of the study: its cell, its sample sizes and its power in the plan."""

    comparison: str
    condition: str
    shares: tuple[float, ...]
    answers: int | None
    """Smallest n from which the power stays above the target, at level alpha."""
    answers_holm: int | None
    """The same at Holm's first level, alpha / m."""
    power: float | None
    """Power at the plan's common size, unadjusted (exact where cheap)."""
    holm_power: float | None
    """Simulated probability that this claim holds after Holm's correction, at that size."""


@dataclass(frozen=True)
class StudyPlan:
    """The plan for a family of claims."""

    test: str
    alpha: float
    target_power: float
    cells: tuple[CellPlan, ...]
    answers_per_cell: int | None
    """The common size per cell: the largest ``answers_holm`` of the cells."""
    participants: int | None
    """Participants for that size (see :func:`participants_needed`)."""
    every_claim: float | None
    """Simulated probability that every claim holds after Holm's correction at that size."""
    simulations: int


def _check_shares(shares: Sequence[float]) -> np.ndarray:
    values = np.asarray(shares, dtype=float)
    if values.ndim != 1 or values.size < 2 or np.any(values < 0) or not math.isclose(
            values.sum(), 1.0, abs_tol=1e-6):
        raise ValueError(f"expected non-negative answer shares summing to 1, got {shares!r}")
    return values / values.sum()


def _check_probability(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, float | int) or not 0 < value < 1:
        raise ValueError(f"{name} must be between 0 and 1, got {value!r}")
    return float(value)


def _check_simulations(simulations: int) -> int:
    if isinstance(simulations, bool) or not isinstance(simulations, int) or simulations < 1:
        raise ValueError(f"simulations must be a positive whole number, got {simulations!r}")
    return simulations


def _check_test(test: str) -> str:
    if test not in TESTS:
        raise ValueError(f"unknown test {test!r}; expected one of {', '.join(TESTS)}")
    return test


def _decisive_pvalues(quixote: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Two-sided exact binomial p-values of an even split (scipy's ``binomtest`` for p = 1/2:
    twice the smaller tail, capped at 1; 1 with no decisive answer)."""
    decisive = quixote + other
    smaller = np.minimum(quixote, other)
    with np.errstate(invalid="ignore"):
        pvalues = np.minimum(1.0, 2 * stats.binom.cdf(smaller, decisive, 0.5))
    return np.where(decisive == 0, 1.0, pvalues)


def _claim_holds(samples: np.ndarray, test: str, alpha: float,
                 direction: int) -> tuple[np.ndarray, np.ndarray]:
    """Per sample (rows: quixote, other, both): its p-value and whether the claim's test
    rejects (in the claimed direction, for ``decisive``) at ``alpha``."""
    if test == "uniform":
        pvalues = read_uniform_pvalues(samples)
        return pvalues, pvalues < alpha
    if test == "chisquare":
        _, pvalues = uniform_chisquare(samples)
        return pvalues, pvalues < alpha
    pvalues = _decisive_pvalues(samples[:, 0], samples[:, 1])
    right_way = np.sign(samples[:, 0] - samples[:, 1]) == direction
    return pvalues, (pvalues < alpha) & right_way


def _direction(shares: np.ndarray) -> int:
    """+1 when the shares favour Quixote over the other agent, -1 when the other, 0 even."""
    return int(np.sign(shares[0] - shares[1]))


def _multinomial_pmf(outcomes: np.ndarray, n: int, probabilities: np.ndarray) -> np.ndarray:
    log_factorials = gammaln(np.arange(n + 1) + 1.0)
    # a zero share makes every outcome with answers in that category impossible (0 * -inf
    # would be nan: those terms are set apart)
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(outcomes > 0, outcomes * np.log(probabilities), 0.0)
    return np.exp(log_factorials[n] - log_factorials[outcomes].sum(axis=1) + terms.sum(axis=1))


def _power_grid(shares: Sequence[np.ndarray], n: int, alphas: Sequence[float], test: str,
                exact_up_to: int, simulations: int,
                generator: np.random.Generator) -> np.ndarray:
    """Power of every cell (rows) at every level (columns) with ``n`` answers per cell."""
    grid = np.empty((len(shares), len(alphas)))
    if n <= exact_up_to:
        outcomes = compositions(n, 3)
        pvalues, _ = _claim_holds(outcomes, test, 1.0, 0)
        for row, probabilities in enumerate(shares):
            pmf = _multinomial_pmf(outcomes, n, probabilities)
            if test == "decisive":
                pmf = pmf * (np.sign(outcomes[:, 0] - outcomes[:, 1]) == _direction(
                    probabilities))
            grid[row] = [pmf[pvalues < alpha].sum() for alpha in alphas]
        # a power is a probability: rounding in the sum of many outcomes' probabilities
        # must not take it past 1 (1.0000000000001)
        return np.clip(grid, 0.0, 1.0)
    for row, probabilities in enumerate(shares):
        samples = generator.multinomial(n, probabilities, size=simulations)
        pvalues, right_way = _claim_holds(samples, test, 1.0, _direction(probabilities))
        if test != "decisive":
            right_way = np.ones(simulations, dtype=bool)
        grid[row] = [np.mean((pvalues < alpha) & right_way) for alpha in alphas]
    return grid


def cell_power(shares: Sequence[float], n: int, alpha: float = 0.05, test: str = "uniform",
               exact_up_to: int = 400, simulations: int = 20000,
               rng: np.random.Generator | int | None = 0) -> float:
    """Power of one cell's test with ``n`` answers: exact up to ``exact_up_to``, else simulated.

    Examples
    --------
    >>> round(cell_power((0.12, 0.52, 0.36), 36), 4)
    0.8467
    """
    probabilities = _check_shares(shares)
    if probabilities.size != 3:
        raise ValueError(f"expected three shares (Quixote, other, both), got {shares!r}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n must be a positive whole number of answers, got {n!r}")
    alpha, test = _check_probability("alpha", alpha), _check_test(test)
    simulations = _check_simulations(simulations)
    return float(_power_grid([probabilities], n, [alpha], test, exact_up_to, simulations,
                             np.random.default_rng(rng))[0, 0])


def simulated_power(shares: Sequence[float], n: int, simulations: int = 2000,
                    alpha: float = 0.05, rng: np.random.Generator | int | None = 0) -> float:
    """Share of ``simulations`` studies with ``n`` answers whose chi-square test has p < alpha.

    Examples
    --------
    >>> simulated_power([0.72, 0.06, 0.22], n=32, simulations=500, rng=1) > 0.95
    True
    """
    probabilities = _check_shares(shares)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n must be a positive whole number of answers, got {n!r}")
    simulations = _check_simulations(simulations)
    alpha = _check_probability("alpha", alpha)
    generator = np.random.default_rng(rng)
    samples = generator.multinomial(n, probabilities, size=simulations)
    _, pvalues = uniform_chisquare(samples)
    return float(np.mean(pvalues < alpha))


def required_answers(shares: Sequence[float], target_power: float = 0.8, alpha: float = 0.05,
                     test: str = "uniform", min_n: int = 3, max_n: int = 200,
                     exact_up_to: int = 400, simulations: int = 20000,
                     seed: int = 0) -> SampleSize:
    """The smallest ``n`` from which the power stays at or above the target, up to ``max_n``.

    Every size from ``min_n`` to ``max_n`` is computed (exactly up to ``exact_up_to``), so
    a size whose power touches the target and then dips below does not count.

    Examples
    --------
    >>> required_answers((0.12, 0.52, 0.36), max_n=80).answers  # the paper's human C2
    36
    """
    (result,) = _required_answers([shares], target_power, [alpha], test, min_n, max_n,
                                  exact_up_to, simulations, seed)[0]
    return result


def _required_answers(cells: Sequence[Sequence[float]], target_power: float,
                      alphas: Sequence[float], test: str, min_n: int, max_n: int,
                      exact_up_to: int, simulations: int,
                      seed: int) -> list[list[SampleSize]]:
    """:func:`required_answers` for many cells and levels at once, sharing the outcomes."""
    shares = [_check_shares(c) for c in cells]
    if any(s.size != 3 for s in shares):
        raise ValueError(f"expected three shares (Quixote, other, both) per cell, got {cells!r}")
    target_power = _check_probability("target_power", target_power)
    alphas = [_check_probability("alpha", a) for a in alphas]
    test = _check_test(test)
    simulations = _check_simulations(simulations)
    if not isinstance(min_n, int) or not isinstance(max_n, int) or not 1 <= min_n <= max_n:
        raise ValueError(f"expected 1 <= min_n <= max_n, got min_n={min_n!r}, max_n={max_n!r}")
    generator = np.random.default_rng(seed)
    sizes = range(min_n, max_n + 1)
    grids = np.stack([_power_grid(shares, n, alphas, test, exact_up_to, simulations,
                                  generator) for n in sizes], axis=-1)
    results = []
    for row, cell in enumerate(cells):
        per_level = []
        for column, alpha in enumerate(alphas):
            curve = tuple((n, float(p)) for n, p in zip(sizes, grids[row, column], strict=True))
            found: tuple[int, float] | None = None
            for n, power in reversed(curve):
                if power < target_power:
                    break
                found = (n, power)
            per_level.append(SampleSize(
                shares=tuple(float(s) for s in cell), alpha=float(alpha),
                target_power=target_power, test=test,
                answers=None if found is None else found[0],
                power=None if found is None else found[1], curve=curve,
                exact_up_to=exact_up_to))
        results.append(per_level)
    return results


def plan_study(cells: Sequence[tuple[str, str, Sequence[float]]], target_power: float = 0.8,
               alpha: float = 0.05, test: str = "uniform", max_n: int = 200,
               exact_up_to: int = 400, simulations: int = 4000, seed: int = 0,
               completion: float = 1.0, comparisons: int | None = None) -> StudyPlan:
    """Plan a family of claims, one per ``(comparison, condition, shares)`` cell.

    Examples
    --------
    >>> plan = plan_study([("human", "C2", (0.12, 0.52, 0.36))], max_n=80, simulations=500)
    >>> plan.answers_per_cell, plan.cells[0].answers
    (36, 36)
    """
    target_power = _check_probability("target_power", target_power)
    alpha, test = _check_probability("alpha", alpha), _check_test(test)
    simulations = _check_simulations(simulations)
    if not cells:
        raise ValueError("a plan needs at least one cell (comparison, condition, shares)")
    m = len(cells)
    levels = [alpha, alpha / m] if m > 1 else [alpha]
    found = _required_answers([shares for _, _, shares in cells], target_power, levels, test,
                              3, max_n, exact_up_to, simulations, seed)
    sizes = [(comparison, condition, tuple(float(s) for s in shares), per_level[0].answers,
              per_level[-1].answers)
             for (comparison, condition, shares), per_level in zip(cells, found, strict=True)]
    reached = [s[4] for s in sizes]
    common = max(reached) if all(r is not None for r in reached) else None
    if common is None:
        planned = tuple(CellPlan(c, k, sh, a, h, None, None) for c, k, sh, a, h in sizes)
        return StudyPlan(test, alpha, target_power, planned, None, None, None, simulations)
    generator = np.random.default_rng(seed)
    pvalues = np.empty((simulations, m))
    holds = np.empty((simulations, m), dtype=bool)
    for column, (_, _, shares) in enumerate(c[:3] for c in cells):
        probabilities = _check_shares(shares)
        samples = generator.multinomial(common, probabilities, size=simulations)
        pvalues[:, column], holds[:, column] = _claim_holds(samples, test, 1.0, _direction(
            probabilities))
    # Holm on the p-values; a decisive claim must also point the claimed way
    claimed = (holm_adjusted(pvalues) <= alpha) & holds
    planned = tuple(
        CellPlan(c, k, sh, a, h, cell_power(sh, common, alpha, test, exact_up_to,
                                            simulations, generator),
                 float(claimed[:, column].mean()))
        for column, (c, k, sh, a, h) in enumerate(sizes))
    per_cell_agents = comparisons if comparisons is not None else len(
        {c for c, _, _ in cells}) or 1
    return StudyPlan(test, alpha, target_power, planned, common,
                     participants_needed(common, completion, per_cell_agents),
                     float(claimed.all(axis=1).mean()), simulations)


def paper_shares(counts: pd.DataFrame) -> pd.DataFrame:
    """Observed answer shares per comparison and condition (columns comparison, condition,
    quixote, other, both), e.g. of :func:`analysis.paper.paper_counts`. Only the paper's two
    comparisons: power plans exist for the paper's cells, not for further agents."""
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


def conservative_shares(shares: pd.DataFrame, shrink: float = 0.5) -> pd.DataFrame:
    """Shares moved ``shrink`` of the way back towards uniform (0: unchanged, 1: uniform).

    Examples
    --------
    >>> frame = pd.DataFrame({"quixote": [0.7], "other": [0.1], "both": [0.2]})
    >>> [round(v, 4) for v in conservative_shares(frame).iloc[0][list(CHOICES)]]
    [0.5167, 0.2167, 0.2667]
    """
    if isinstance(shrink, bool) or not isinstance(shrink, float | int) or not 0 <= shrink <= 1:
        raise ValueError(f"shrink must be between 0 and 1, got {shrink!r}")
    result = shares.copy()
    columns = list(CHOICES)
    result[columns] = (1 - shrink) * shares[columns] + shrink / len(columns)
    return result


def participants_needed(answers_per_cell: int, completion: float = 1.0,
                        comparisons: int = len(COMPARISONS)) -> int:
    """Participants needed for ``answers_per_cell`` answers in every cell (see module
    docstring); ``completion`` is the share of the three conditions a participant answers,
    ``comparisons`` the number of agents Quixote is compared with.

    Examples
    --------
    >>> participants_needed(40, completion=0.8)
    100
    """
    if isinstance(completion, bool) or not isinstance(completion, float | int) or not (
            0 < completion <= 1):
        raise ValueError(f"completion must be in (0, 1], got {completion!r}")
    return math.ceil(comparisons * answers_per_cell / completion - 1e-9)
