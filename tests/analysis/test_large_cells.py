"""A cell too large to enumerate the exact multinomial test: the analysis reads the
chi-square p-value there and says so, instead of stopping."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from scipy import stats

from analysis.exact_multinomial import can_enumerate
from analysis.loading import validate_answers
from analysis.settings import AnalysisSettings
from analysis.study_analysis import analyze_answers
from quixote.cli import main

QUICK = AnalysisSettings(bootstrap=20, permutations=200)
BUTTON = {(1, "quixote"): "first", (1, "other"): "second", (2, "quixote"): "second",
          (2, "other"): "first"}


def cell_rows(template, comparison, condition, counts, first=0):
    """One row per answer of a cell, each by a participant of its own."""
    rows = []
    for choice, count in zip(("quixote", "other", "both"), counts, strict=True):
        for _ in range(count):
            number = first + len(rows)
            position = 1 + number % 2
            rows.append(dict(template, answer_id=f"{comparison}-{condition}-{number}",
                             participant=f"p{number}", condition=condition,
                             comparison=comparison, choice=choice, quixote_position=position,
                             answer="both" if choice == "both" else BUTTON[(position, choice)]))
    return rows


def test_the_first_size_too_large_to_enumerate():
    assert can_enumerate(3160, 3) and not can_enumerate(3161, 3)


def test_analyze_reads_the_chisquare_pvalue_of_a_cell_too_large_to_enumerate(
        tmp_path, capsys, rows, write_export):
    big = (1100, 1000, 1061)  # 3,161 answers
    path = tmp_path / "big.csv"
    write_export(path, cell_rows(rows[0], "baseline", "C1", big)
                 + cell_rows(rows[0], "human", "C1", (3, 9, 21), first=len(big) * 2000))
    settings = tmp_path / "quick.toml"
    settings.write_text("[ranking]\nbootstrap = 20\n[participants]\npermutations = 200\n")
    assert main(["analyze", "--responses", str(path), "--json", "--settings",
                 str(settings)]) == 0
    document = json.loads(capsys.readouterr().out)
    baseline, human = document["tests"]
    reference = stats.chisquare(big)
    assert baseline["counts"] == dict(zip(("quixote", "other", "both"), big, strict=True))
    assert baseline["exact_pvalue"] is None and baseline["uniform_test"] == "chisquare"
    assert baseline["uniform_pvalue"] == pytest.approx(reference.pvalue, rel=1e-12)
    assert baseline["statistic"] == pytest.approx(reference.statistic, rel=1e-12)
    assert human["exact_pvalue"] is not None
    assert any("Quixote vs Baseline, C1: 3,161 answers have 5,000,703 possible outcomes, "
               "more than the 5,000,000 the exact multinomial test enumerates" in check
               for check in document["checks"])
    assert main(["analyze", "--responses", str(path), "--settings", str(settings)]) == 0
    report = capsys.readouterr().out
    assert "| Quixote vs Baseline | C1 | 3161 | 1100 | 1000 | 1061 |" in report
    # Holm over the two tests leaves the larger p-value as it is
    assert f"| {reference.pvalue:.3g} | {reference.pvalue:.3g} | - |" in report
    assert "Quixote vs Baseline, C1: " in report and "chi-square(2, n = 3161) = " in report


def test_the_balance_check_of_three_large_comparisons_falls_back_to_chisquare(rows):
    shown = {"baseline": (400, 300, 400), "human": (300, 400, 400), "locality": (350, 350, 450)}
    answers = []
    for comparison, counts in shown.items():
        answers += cell_rows(rows[0], comparison, "C1", counts, first=len(answers))
    assert not can_enumerate(len(answers), 3)
    frame = validate_answers(pd.DataFrame(answers).astype(str))
    result = analyze_answers(frame, "three agents", settings=QUICK)
    pvalue = stats.chisquare([1100, 1100, 1150]).pvalue
    assert (f"Assignment balance, C1: answers 1100 against Baseline; 1100 against Human; 1150 "
            f"against Locality (chi-square test (too many answers to enumerate the exact "
            f"test) of equal chances, p = {pvalue:.3g}).") in result.checks
    assert all(t.enumerated for t in result.tests)
