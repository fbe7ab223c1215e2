"""The power simulation against an exact computation, and its planning arithmetic."""

from __future__ import annotations

import math

import pytest
from scipy import stats

from analysis import paper, power
from analysis.exact_multinomial import compositions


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


def test_required_answers_is_the_first_size_reaching_the_target():
    shares = (0.12, 0.52, 0.36)  # the paper's human C2 shares
    result = power.required_answers(shares, target_power=0.8, simulations=3000, seed=5)
    assert result.power >= 0.8
    assert all(p < 0.8 for n, p in result.curve[:-1])
    assert result.curve[-1] == (result.answers, result.power)
    # the exact power agrees on which side of the target the found size lies
    assert exact_power(shares, result.answers + 2) > 0.78
    assert exact_power(shares, result.answers - 3) < 0.8
    again = power.required_answers(shares, target_power=0.8, simulations=3000, seed=5)
    assert again == result


def test_unreachable_target_is_reported_not_faked():
    result = power.required_answers((1 / 3, 1 / 3, 1 / 3), target_power=0.5, simulations=500,
                                    max_n=30)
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
    (lambda: power.required_answers((0.5, 0.5), min_n=9, max_n=3), "expected 1 <= min_n"),
    (lambda: power.participants_needed(10, completion=0), "completion must be in (0, 1]"),
])
def test_bad_planning_input_is_refused(call, message):
    with pytest.raises(ValueError) as error:
        call()
    assert message in str(error.value)
