"""Every statistic against an independent computation: closed forms, scipy, brute force."""

from __future__ import annotations

import itertools
import math
import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from analysis import exact_multinomial, family_of_tests, goodness_of_fit, intervals, paper
from analysis.order_effect import order_effects

PAPER_CELLS = [(23, 2, 7), (28, 10, 4), (23, 8, 3), (3, 9, 21), (3, 13, 9), (8, 20, 5)]
PAPER_PVALUES = [1.26e-5, 1.45e-5, 7.06e-5, 4.83e-4, 0.0478, 3.26e-3]


def sig3(x: float) -> str:
    return f"{x:.3g}"


@pytest.mark.parametrize(("observed", "expected_p"), list(zip(PAPER_CELLS, PAPER_PVALUES,
                                                              strict=True)))
def test_chisquare_matches_the_closed_form_and_the_paper(observed, expected_p):
    result = goodness_of_fit.chisquare_uniform(observed)
    n = sum(observed)
    by_hand = sum((o - n / 3) ** 2 / (n / 3) for o in observed)
    assert result.statistic == pytest.approx(by_hand, rel=1e-12)
    # chi-square with 2 degrees of freedom has survival function exp(-x / 2)
    assert result.pvalue == pytest.approx(math.exp(-by_hand / 2), rel=1e-10)
    assert sig3(result.pvalue) == sig3(expected_p)
    assert (result.dof, result.n, result.expected) == (2, n, (n / 3,) * 3)


def test_the_papers_six_pvalues_come_out_of_the_shipped_counts():
    tests = family_of_tests.choice_tests(paper.paper_counts())
    reported = paper.paper_reported().chisquare_pvalues
    assert len(tests) == 6
    for test in tests:
        assert sig3(test.chisquare.pvalue) == sig3(reported[test.comparison][test.condition])
    assert [sig3(t.chisquare.pvalue) for t in tests] == [sig3(p) for p in PAPER_PVALUES]


# expected counts of at least 5 per category, where the chi-square does not warn
@given(st.lists(st.integers(0, 40), min_size=2, max_size=5).filter(
    lambda c: sum(c) >= 5 * len(c)))
@settings(max_examples=40, deadline=None)
def test_chisquare_agrees_with_scipy_for_any_counts(observed):
    result = goodness_of_fit.chisquare_uniform(observed)
    reference = stats.chisquare(observed)
    assert result.statistic == pytest.approx(reference.statistic, rel=1e-12, abs=1e-12)
    assert result.pvalue == pytest.approx(reference.pvalue, rel=1e-9, abs=1e-300)
    assert result.dof == len(observed) - 1


def test_small_expected_counts_warn():
    with pytest.warns(UserWarning, match=r"expected count 4.67 per category .* under 5"):
        goodness_of_fit.chisquare_uniform([10, 2, 2])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        goodness_of_fit.chisquare_uniform([5, 5, 5])


def test_a_family_with_a_small_cell_warns_and_still_tests_it(export_rows_counts):
    with pytest.warns(UserWarning, match="under 5"):
        tests = family_of_tests.choice_tests(export_rows_counts)
    assert len(tests) == 1 and tests.tests[0].chisquare.n == 4


@pytest.fixture
def export_rows_counts():
    counts = paper.paper_counts()
    counts["count"] = 0
    cell = (counts["comparison"] == "human") & (counts["condition"] == "C2")
    counts.loc[cell, "count"] = [3, 1, 0]
    return counts


def brute_force_exact_pvalue(observed, shares=None):
    """Enumerate every outcome with exact rational probabilities."""
    k, n = len(observed), sum(observed)
    shares = [Fraction(1, k)] * k if shares is None else shares

    def probability(outcome):
        p = Fraction(math.factorial(n))
        for count, share in zip(outcome, shares, strict=True):
            p *= share ** count / math.factorial(count)
        return p

    observed_p = probability(observed)
    outcomes = [o for o in itertools.product(range(n + 1), repeat=k) if sum(o) == n]
    return float(sum(p for p in map(probability, outcomes) if p <= observed_p))


@given(st.lists(st.integers(0, 6), min_size=2, max_size=4).filter(lambda c: sum(c) > 0))
@settings(max_examples=60, deadline=None)
def test_exact_multinomial_matches_brute_force_enumeration(observed):
    assert exact_multinomial.exact_multinomial_pvalue(observed) == pytest.approx(
        brute_force_exact_pvalue(observed), rel=1e-9)


def test_exact_multinomial_with_unequal_null_shares():
    shares = [Fraction(1, 2), Fraction(1, 4), Fraction(1, 4)]
    observed = [1, 4, 2]
    assert exact_multinomial.exact_multinomial_pvalue(observed, [0.5, 0.25, 0.25]) == \
        pytest.approx(brute_force_exact_pvalue(observed, shares), rel=1e-9)


def test_exact_binomial_is_the_two_category_case():
    # with two categories the exact multinomial test is scipy's exact binomial test
    for k, n in [(3, 17), (9, 20), (0, 12), (15, 30)]:
        assert exact_multinomial.exact_multinomial_pvalue([k, n - k]) == pytest.approx(
            stats.binomtest(k, n, 0.5).pvalue, rel=1e-9)


def test_exact_pvalues_of_the_paper_are_close_to_the_chisquare_ones():
    for observed in PAPER_CELLS:
        exact = exact_multinomial.exact_multinomial_pvalue(observed)
        assert exact == pytest.approx(brute_force_exact_pvalue(observed), rel=1e-9)
        chi = goodness_of_fit.chisquare_uniform(observed).pvalue
        assert 0.5 < exact / chi < 2  # the approximation is fair at these n


def test_cohens_w_is_root_chisquare_over_n():
    for observed in PAPER_CELLS:
        n = sum(observed)
        assert goodness_of_fit.cohens_w(observed) == pytest.approx(
            math.sqrt(stats.chisquare(observed).statistic / n), rel=1e-12)
    assert goodness_of_fit.cohens_w([4, 4, 4]) == 0.0


@pytest.mark.parametrize("observed", PAPER_CELLS + [(0, 5, 30), (12, 0, 0)])
def test_goodman_intervals_are_bonferroni_wilson_intervals(observed):
    n = sum(observed)
    for confidence in (0.95, 0.9):
        found = intervals.goodman_intervals(observed, ["q", "o", "b"], confidence)
        for interval, count in zip(found, observed, strict=True):
            wilson = stats.binomtest(count, n).proportion_ci(
                confidence_level=1 - (1 - confidence) / 3, method="wilson")
            assert interval.low == pytest.approx(wilson.low, abs=1e-12)
            assert interval.high == pytest.approx(wilson.high, abs=1e-12)
            assert interval.low <= interval.share == count / n <= interval.high


def test_goodman_intervals_cover_jointly_at_least_nominally():
    # coverage of the three intervals together, over simulated samples from known shares
    rng = np.random.default_rng(7)
    truth = np.array([0.6, 0.25, 0.15])
    samples = rng.multinomial(60, truth, size=2000)
    covered = 0
    for sample in samples:
        found = intervals.goodman_intervals(sample)
        covered += all(i.low <= p <= i.high for i, p in zip(found, truth, strict=True))
    assert covered / len(samples) >= 0.93


def closed_testing_holm(pvalues):
    """Holm as the closed testing procedure over Bonferroni tests of every intersection."""
    m = len(pvalues)
    adjusted = []
    for i in range(m):
        worst = 0.0
        for size in range(1, m + 1):
            for subset in itertools.combinations(range(m), size):
                if i in subset:
                    worst = max(worst, min(1.0, size * min(pvalues[j] for j in subset)))
        adjusted.append(worst)
    return adjusted


@given(st.lists(st.floats(0, 1), min_size=1, max_size=6))
@settings(max_examples=60, deadline=None)
def test_holm_matches_closed_testing(pvalues):
    assert family_of_tests.holm_adjust(pvalues) == pytest.approx(closed_testing_holm(pvalues),
                                                             abs=1e-12)


def test_holm_of_the_papers_family():
    tests = family_of_tests.choice_tests(paper.paper_counts())
    assert [t.holm_pvalue for t in tests] == pytest.approx(
        closed_testing_holm([t.chisquare.pvalue for t in tests]), rel=1e-12)
    assert tests.get("human", "C2").holm_pvalue == pytest.approx(0.04783, rel=1e-3)


def brute_force_binomial_pvalue(k, n):
    """Two-sided exact binomial test at 1/2: outcomes no more probable than the observed."""
    return sum(math.comb(n, i) for i in range(n + 1) if math.comb(n, i) <= math.comb(n, k)) \
        / 2 ** n


def test_order_effect_counts_sides_and_leaves_out_ties():
    import pandas as pd

    # 10 chose the first replay, 3 the second, 4 ties, 1 unknown, 1 preview (left out)
    answers = pd.DataFrame({
        "comparison": ["baseline"] * 10 + ["human"] * 9,
        "choice": (["quixote"] * 7 + ["other"] * 2 + ["both"]
                   + ["other"] * 4 + ["both"] * 3 + ["quixote", "quixote"]),
        "answer": (["first"] * 6 + [None] + ["second", None, "both"]
                   + [None, None, "first", "second"] + ["both"] * 3 + [None, "first"]),
        "quixote_position": pd.array([1] * 6 + [2, 1, 2, 1] + [2, 2, 2, 1, 2, 2, 2, pd.NA, 1],
                                     dtype="Int64"),
        "preview": [False] * 18 + [True],
    })
    everything, baseline, human = order_effects(answers)
    assert (everything.first, everything.second, everything.ties, everything.unknown) == \
        (10, 3, 4, 1)
    assert everything.pvalue == pytest.approx(brute_force_binomial_pvalue(10, 13), rel=1e-12)
    assert (baseline.first, baseline.second) == (7, 2)
    assert (human.first, human.second, human.unknown) == (3, 1, 1)
    assert human.pvalue == pytest.approx(brute_force_binomial_pvalue(3, 4), rel=1e-12)


def test_order_effect_is_skipped_without_positions():
    from analysis.tables import answers_from_counts

    for effect in order_effects(answers_from_counts(paper.paper_counts())):
        assert effect.pvalue is None
        assert effect.skipped.startswith("positions unknown")


@pytest.mark.parametrize(("bad", "error", "message"), [
    ([3, -1, 2], ValueError, "expected non-negative whole-number counts, got [3, -1, 2]"),
    ([1.5, 2, 2], ValueError, "non-negative whole-number counts"),
    ([0, 0, 0], ValueError, "expected at least one answer"),
    ([7], ValueError, "expected at least two category counts"),
    ("abc", TypeError, "expected a sequence of counts, got 'abc'"),
    (["a", "b"], TypeError, "expected whole-number counts"),
])
def test_bad_counts_are_refused(bad, error, message):
    for statistic in (goodness_of_fit.chisquare_uniform, goodness_of_fit.cohens_w,
                      exact_multinomial.exact_multinomial_pvalue,
                      intervals.goodman_intervals):
        with pytest.raises(error) as raised:
            statistic(bad)
        assert message in str(raised.value)


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="confidence must be between 0 and 1, got 1.5"):
        intervals.goodman_intervals([1, 2, 3], confidence=1.5)
    with pytest.raises(ValueError, match="expected 3 positive null shares summing to 1"):
        exact_multinomial.exact_multinomial_pvalue([1, 2, 3], [0.5, 0.5, 0.5])
    with pytest.raises(ValueError, match="more than 5000000 to enumerate"):
        exact_multinomial.exact_multinomial_pvalue([5000, 5000, 0])
    with pytest.raises(ValueError, match=r"expected p-values between 0 and 1, got \[0.2, 1.2\]"):
        family_of_tests.holm_adjust([0.2, 1.2])


def test_results_are_immutable_and_become_frames():
    result = goodness_of_fit.chisquare_uniform([23, 2, 7])
    with pytest.raises(AttributeError):
        result.pvalue = 0.5
    frame = result.to_frame()
    assert frame.shape[0] == 1 and frame.at[0, "dof"] == 2
    tests = family_of_tests.choice_tests(paper.paper_counts())
    table = tests.to_frame()
    assert table.shape[0] == 6
    assert table[["quixote", "other", "both"]].to_numpy().tolist() == [list(c) for c in
                                                                       PAPER_CELLS]
    assert table["pvalue"].tolist() == [t.chisquare.pvalue for t in tests]


@given(st.lists(st.lists(st.floats(0, 1), min_size=4, max_size=4), min_size=1, max_size=8),
       st.sampled_from([0.01, 0.05, 0.1]))
@settings(max_examples=60, deadline=None)
def test_holm_on_many_families_is_holm_on_each_and_rejects_as_the_step_down_rule(rows, alpha):
    pvalues = np.array(rows)
    adjusted = family_of_tests.holm_adjusted(pvalues)
    for row, got in zip(rows, adjusted, strict=True):
        assert tuple(got) == family_of_tests.holm_adjust(row)
        order = np.argsort(row, kind="stable")  # reject the i-th smallest while p <= a/(m-i)
        passed = np.cumprod([row[j] <= alpha / (len(row) - i) for i, j in enumerate(order)])
        step_down = np.empty(len(row), dtype=bool)
        step_down[order] = passed.astype(bool)
        boundary = np.isclose(np.array(row)[order] * (len(row) - np.arange(len(row))), alpha)
        if not boundary.any():  # p x (m - i) = alpha exactly is one rounding either way
            assert ((got <= alpha) == step_down).all()
