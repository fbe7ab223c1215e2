"""The power simulation against an exact computation, and its planning arithmetic."""

from __future__ import annotations

import math
import warnings
from fractions import Fraction

import numpy as np
import pytest
from scipy import stats

from analysis import paper, power
from analysis.exact_multinomial import compositions
from analysis.family_of_tests import choice_tests
from analysis.uniform_pvalue import read_uniform_pvalues


def exact_power(shares, n, alpha=0.05):
    """Sum the multinomial probability of every outcome the chi-square test rejects."""
    outcomes = compositions(n, len(shares))
    pmf = stats.multinomial.pmf(outcomes, n, shares)
    pvalues = stats.chisquare(outcomes, axis=1).pvalue
    return float(pmf[pvalues < alpha].sum())


@pytest.mark.parametrize(("shares", "n"), [((0.5, 0.3, 0.2), 30), ((0.12, 0.52, 0.36), 25),
                                           ((1 / 3, 1 / 3, 1 / 3), 40)])
def test_simulated_power_matches_exact_enumeration(shares, n):
    simulations = 20_000
    exact = exact_power(shares, n)
    simulated = power.simulated_power(shares, n, simulations, rng=11)
    standard_error = math.sqrt(exact * (1 - exact) / simulations)
    assert abs(simulated - exact) < 4 * standard_error + 1e-9


@pytest.mark.parametrize(("shares", "n"), [((0.12, 0.52, 0.36), 36), ((0.5, 0.3, 0.2), 30),
                                           ((0.0, 0.6, 0.4), 12)])
def test_exact_cell_power_is_the_enumerated_power(shares, n):
    assert power.cell_power(shares, n, test="chisquare") == pytest.approx(
        exact_power(shares, n), rel=1e-9)


def integer_exact_pvalues(n):
    """Exact multinomial p-value under uniform of every outcome of n, by integer arithmetic:
    outcome o's p-value sums the outcomes whose a! b! c! is at least o's."""
    outcomes = [(a, b, n - a - b) for a in range(n + 1) for b in range(n - a + 1)]
    keys = [math.prod(math.factorial(x) for x in o) for o in outcomes]
    weights = [Fraction(math.factorial(n), key) for key in keys]
    return {o: float(sum(w for w, other in zip(weights, keys, strict=True) if other >= key)
                     / 3 ** n) for o, key in zip(outcomes, keys, strict=True)}


def report_power(shares, n, alpha=0.05):
    """The power of the p-value the report reads: exact below 15 answers (expected counts
    under 5), scipy's chi-square from 15."""
    if n / 3 >= 5:
        return exact_power(shares, n, alpha)
    pvalues = integer_exact_pvalues(n)
    outcomes = np.array(list(pvalues))
    pmf = stats.multinomial.pmf(outcomes, n, shares)
    return float(sum(p for p, o in zip(pmf, pvalues, strict=True) if pvalues[o] < alpha))


@pytest.mark.parametrize(("shares", "n"), [((0.8, 0.1, 0.1), 10), ((0.8, 0.1, 0.1), 14),
                                           ((0.8, 0.1, 0.1), 15), ((0.0, 0.6, 0.4), 12),
                                           ((0.12, 0.52, 0.36), 36)])
def test_the_plans_power_is_the_power_of_the_test_the_report_reads(shares, n):
    assert power.cell_power(shares, n) == pytest.approx(report_power(shares, n), rel=1e-9)


def test_a_small_plan_reaches_the_power_of_the_exact_test_it_will_be_read_with():
    shares = (0.8, 0.1, 0.1)
    # the chi-square alone: 10 answers at power 0.879, but the report reads the exact
    # p-value there, whose power at 10 answers is 0.739
    assert power.required_answers(shares, max_n=60, test="chisquare").answers == 10
    assert power.cell_power(shares, 10) == pytest.approx(0.7393, abs=1e-4)
    plan = power.required_answers(shares, max_n=60)
    assert plan.test == "uniform" and plan.answers == 12
    assert plan.power == pytest.approx(report_power(shares, 12), rel=1e-9)
    assert plan.power > 0.8
    assert all(report_power(shares, n) >= 0.8 for n in range(12, 31))
    assert report_power(shares, 11) < 0.8


def test_the_report_and_the_plan_read_the_same_pvalue_on_either_side_of_the_threshold():
    for observed in [(9, 3, 2), (10, 2, 2), (10, 3, 2), (11, 2, 2), (1, 1, 12), (6, 5, 5)]:
        counts = paper.paper_counts()
        counts["count"] = 0
        cell = (counts["comparison"] == "human") & (counts["condition"] == "C2")
        counts.loc[cell, "count"] = list(observed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # expected counts under 5 warn; not the point
            test = choice_tests(counts).get("human", "C2")
        assert test.uniform_test == ("exact" if sum(observed) < 15 else "chisquare")
        assert read_uniform_pvalues(np.array([observed]))[0] == test.uniform_pvalue


def decisive_power(shares, n, alpha=0.05):
    """The directional claim: the binomial test rejects and points the assumed way."""
    total = 0.0
    for q, o, b in compositions(n, 3):
        if q + o and stats.binomtest(q, q + o).pvalue < alpha and (q > o) == (
                shares[0] > shares[1]) and q != o:
            total += stats.multinomial.pmf([q, o, b], n, shares)
    return total


def test_exact_decisive_power_is_the_enumerated_power():
    for shares, n in [((0.12, 0.52, 0.36), 30), ((0.6, 0.2, 0.2), 17)]:
        assert power.cell_power(shares, n, test="decisive") == pytest.approx(
            decisive_power(shares, n), rel=1e-9)


def test_the_plan_is_the_size_from_which_power_stays_above_the_target():
    human_c2 = power.required_answers((0.12, 0.52, 0.36), max_n=90)
    human_c1 = power.required_answers((3 / 33, 9 / 33, 21 / 33), max_n=90)
    assert (human_c2.answers, human_c1.answers) == (36, 20)
    for result in (human_c2, human_c1):
        after = [p for n, p in result.curve if n >= result.answers]
        assert min(after) >= 0.8
        assert dict(result.curve)[result.answers - 1] < 0.8
    # the curve zigzags: human C3 first touches 0.8 at 27 answers and dips below again
    human_c3 = power.required_answers((8 / 33, 20 / 33, 5 / 33), max_n=90)
    touched = next(n for n, p in human_c3.curve if p >= 0.8)
    assert (touched, human_c3.answers) == (27, 29)


def test_holm_and_every_claim_against_independent_computations():
    shares = power.paper_shares(paper.paper_counts())
    cells = [(r.comparison, r.condition, (r.quixote, r.other, r.both))
             for r in shares.itertuples(index=False)]
    plan = power.plan_study(cells, max_n=90, simulations=4000, seed=3)
    # at Holm's first level alpha / 6 every cell needs more answers
    assert all(c.answers_holm > c.answers for c in plan.cells)
    assert plan.answers_per_cell == max(c.answers_holm for c in plan.cells)
    assert plan.participants == 2 * plan.answers_per_cell
    # the paper's design, 35 answers per cell: every claim holds (unadjusted) with the
    # product of the six exact powers, since the cells are independent
    exact_all = math.prod(exact_power(s, 35) for _, _, s in cells)
    assert exact_all == pytest.approx(0.665, abs=0.001)
    at_35 = power.plan_study(cells, max_n=35, simulations=4000, seed=3)
    assert at_35.answers_per_cell is None  # 35 is not enough for every cell under Holm
    # with Holm, every claim holding is no more likely than without it
    error = 3 * math.sqrt(0.25 / 4000)
    assert plan.every_claim <= math.prod(c.power for c in plan.cells) + error
    assert plan.every_claim >= 0.8 - error


def test_conservative_shares_are_the_default_and_halve_the_effect():
    shares = power.paper_shares(paper.paper_counts())
    shrunk = power.conservative_shares(shares, 0.5)
    for (_, row), (_, small) in zip(shares.iterrows(), shrunk.iterrows(), strict=True):
        observed = np.array([row.quixote, row.other, row.both])
        halved = np.array([small.quixote, small.other, small.both])
        w = np.sqrt(((observed - 1 / 3) ** 2 * 3).sum())
        assert np.sqrt(((halved - 1 / 3) ** 2 * 3).sum()) == pytest.approx(w / 2)


def test_unreachable_target_is_reported_not_faked():
    result = power.required_answers((1 / 3, 1 / 3, 1 / 3), target_power=0.5, max_n=30)
    assert result.answers is None and result.power is None and len(result.curve) == 28
    # under the null the rejection rate is about alpha
    assert max(p for _, p in result.curve) < 0.12


def test_paper_shares_and_participants():
    shares = power.paper_shares(paper.paper_counts())
    assert len(shares) == 6
    row = shares.query("comparison == 'baseline' and condition == 'C1'").iloc[0]
    assert (row.quixote, row.other, row.both) == pytest.approx((23 / 32, 2 / 32, 7 / 32))
    assert power.participants_needed(40) == 80
    assert power.participants_needed(40, completion=2.4 / 3) == 100


@pytest.mark.parametrize(("call", "message"), [
    (lambda: power.simulated_power((0.5, 0.6, 0.1), 10), "summing to 1, got (0.5, 0.6, 0.1)"),
    (lambda: power.simulated_power((0.5, 0.5), 0), "n must be a positive whole number"),
    (lambda: power.simulated_power((0.5, 0.5), 10, alpha=2), "alpha must be between 0 and 1"),
    (lambda: power.required_answers((0.5, 0.3, 0.2), min_n=9, max_n=3), "expected 1 <= min_n"),
    (lambda: power.required_answers((0.5, 0.5)), "expected three shares (Quixote, other, both)"),
    (lambda: power.cell_power((0.5, 0.3, 0.2), 10, test="chi"), "unknown test 'chi'"),
    (lambda: power.participants_needed(10, completion=0), "completion must be in (0, 1]"),
])
def test_bad_planning_input_is_refused(call, message):
    with pytest.raises(ValueError) as error:
        call()
    assert message in str(error.value)


def test_power_is_a_probability_where_rounding_would_take_it_past_one():
    # summed over every outcome, the rounding came to 1.0000000000000917 here
    assert 1 - 1e-12 < power.cell_power((0.7, 0.1, 0.2), 150) <= 1.0
    curve = power.required_answers((0.9, 0.05, 0.05), max_n=120).curve
    assert all(0.0 <= p <= 1.0 for _, p in curve)
