"""Tests that match the claims: directional and equivalence tests, and sentences that say
only what their test supports."""

from __future__ import annotations

import json

import pytest
from scipy import stats
from statsmodels.stats.proportion import binom_tost

from analysis import directional, family_of_tests, paper, report
from quixote.cli import main


def counts_with(cell: tuple[str, str], observed: list[int]):
    counts = paper.paper_counts()
    counts["count"] = 0
    chosen = (counts["comparison"] == cell[0]) & (counts["condition"] == cell[1])
    counts.loc[chosen, "count"] = observed
    return counts


@pytest.mark.parametrize(("quixote", "other"), [(23, 2), (3, 13), (8, 20), (0, 0), (5, 5),
                                                (0, 7), (40, 38)])
def test_decisive_test_is_scipys_exact_binomial(quixote, other):
    test = directional.decisive_test(quixote, other)
    if quixote + other == 0:
        assert test.pvalue is None and test.favoured is None
        return
    assert test.pvalue == pytest.approx(stats.binomtest(quixote, quixote + other).pvalue,
                                        rel=1e-12)
    assert test.favoured == (None if quixote == other else
                             "quixote" if quixote > other else "other")


@pytest.mark.parametrize(("quixote", "other", "margin"), [(50, 50, 0.15), (3, 13, 0.15),
                                                         (60, 40, 0.1), (120, 110, 0.05),
                                                         (1, 1, 0.2)])
def test_equivalence_test_is_statsmodels_tost(quixote, other, margin):
    mine = directional.equivalence_test(quixote, other, margin)
    n = quixote + other
    reference, _, _ = binom_tost(quixote, n, 0.5 - margin, 0.5 + margin)
    assert mine.pvalue == pytest.approx(float(reference), rel=1e-10)
    assert mine.margin == margin


def test_equivalence_refuses_a_bad_margin():
    with pytest.raises(ValueError, match="margin must be between 0 and 0.5, got 0.6"):
        directional.equivalence_test(3, 4, 0.6)


def test_human_c2_gets_its_direction_from_the_binomial_test_not_the_chi_square():
    tests = family_of_tests.choice_tests(paper.paper_counts())
    human_c2 = tests.get("human", "C2")
    # every Goodman interval contains 1/3: the chi-square alone shows no direction
    assert all(i.low < 1 / 3 < i.high for i in human_c2.intervals)
    sentence = report.result_sentence(human_c2)
    assert "skewed towards" not in sentence
    assert ("the human agent was chosen more often than Quixote, significantly on its own but "
            "not after Holm's correction over the directional tests: 13 of the 16 answers"
            in sentence)
    assert "exact binomial p = 0.0213, p = 0.0638 after the correction" in sentence


def test_a_tiny_cell_reads_the_exact_pvalue_and_claims_nothing():
    counts = counts_with(("human", "C3"), [0, 0, 3])
    with pytest.warns(UserWarning, match="under 5"):
        test = family_of_tests.choice_tests(counts).get("human", "C3")
    assert test.chisquare.pvalue < 0.05 < test.exact_pvalue == pytest.approx(1 / 9)
    sentence = report.result_sentence(test)
    assert "skewed" not in sentence and "not significantly different from uniform" in sentence
    assert "exact multinomial p = 0.111" in sentence and "no answer chose one agent" in sentence


def test_not_uniform_without_direction_says_so():
    test = family_of_tests.choice_tests(paper.paper_counts()).get("human", "C1")
    sentence = report.result_sentence(test)
    assert sentence.startswith("Quixote vs Human, C1: the answers were not uniform")
    assert "neither agent was chosen significantly more often" in sentence
    assert "no evidence that they are as humanlike as each other" in sentence


def test_equivalence_is_claimed_only_when_shown():
    test = family_of_tests.choice_tests(counts_with(("human", "C1"), [80, 82, 40])).get(
        "human", "C1")
    assert test.equivalence.pvalue < 0.05
    assert "were judged as humanlike as each other" in report.result_sentence(test)


def test_json_tests_gain_decisive_and_equivalence(capsys, tmp_path):
    settings = tmp_path / "quick.toml"
    settings.write_text("[ranking]\nbootstrap = 200\n[participants]\npermutations = 1000\n")
    assert main(["analyze", "--paper", "--json", "--settings", str(settings)]) == 0
    document = json.loads(capsys.readouterr().out)
    first = document["tests"][0]
    assert first["decisive"]["quixote"] == 23 and first["decisive"]["other"] == 2
    assert first["decisive"]["pvalue"] == pytest.approx(stats.binomtest(23, 25).pvalue)
    assert first["equivalence"]["margin"] == 0.15
    assert 0 < first["equivalence"]["pvalue"] <= 1
    # the paper's six chi-square p-values, exactly as before
    assert [f"{t['pvalue']:.3g}" for t in document["tests"]] == [
        "1.26e-05", "1.45e-05", "7.06e-05", "0.000483", "0.0478", "0.00326"]
    assert [a["agent"] for a in document["ranking"]] == ["human", "quixote", "baseline"]
    assert all(set(a) == {"agent", "strength", "ci_low", "ci_high"} and
               a["ci_low"] < a["strength"] < a["ci_high"] for a in document["ranking"])


def test_the_margin_comes_from_the_settings_file(tmp_path, capsys):
    settings = tmp_path / "analysis.toml"
    settings.write_text("[tests]\nequivalence_margin = 0.2\n[ranking]\nbootstrap = 20\n")
    assert main(["analyze", "--paper", "--json", "--settings", str(settings)]) == 0
    document = json.loads(capsys.readouterr().out)
    assert {t["equivalence"]["margin"] for t in document["tests"]} == {0.2}
    settings.write_text("[tests]\nequivalence_margin = 0.7\n")
    assert main(["analyze", "--paper", "--settings", str(settings)]) == 2
    assert (f"{settings}: line 2: tests.equivalence_margin: 0.7 is not valid; expected a real "
            "number above 0.0 and below 0.5" in capsys.readouterr().err)
