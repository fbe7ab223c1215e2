"""Figures, the written report, and the ``quixote analyze`` / ``quixote power`` commands."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.container import BarContainer, ErrorbarContainer
from matplotlib.figure import Figure

from analysis import figures, report, study_analysis
from analysis.settings import AnalysisSettings
from quixote.cli import main

QUICK = AnalysisSettings(bootstrap=100, permutations=500)


@pytest.fixture(scope="module")
def paper_analysis():
    return study_analysis.analyze_paper(settings=QUICK)


@pytest.fixture
def quick(tmp_path):
    """``--settings`` with a small bootstrap, for command-line runs."""
    path = tmp_path / "quick.toml"
    path.write_text("[ranking]\nbootstrap = 100\n[participants]\npermutations = 500\n")
    return ["--settings", str(path)]


@pytest.mark.parametrize("comparison", ["baseline", "human"])
def test_share_figure_has_nine_bars_with_their_intervals(paper_analysis, comparison):
    ax = figures.plot_shares(paper_analysis.tests, comparison)
    bars = [c for c in ax.containers if isinstance(c, BarContainer)]
    errors = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    assert [len(b) for b in bars] == [3, 3, 3]
    assert len(errors) == 3
    for choice_index, (bar_group, error) in enumerate(zip(bars, errors, strict=True)):
        segments = error.lines[2][0].get_segments()
        assert len(segments) == 3
        for condition, bar, segment in zip(("C1", "C2", "C3"), bar_group, segments,
                                           strict=True):
            interval = paper_analysis.tests.get(comparison, condition).intervals[choice_index]
            assert bar.get_height() == pytest.approx(interval.share)
            assert sorted(np.asarray(segment)[:, 1]) == pytest.approx(
                [interval.low, interval.high])


def test_figure_draws_on_given_axes_and_saves_png_and_svg(paper_analysis, tmp_path):
    figure = Figure()
    ax = figure.subplots()
    assert figures.plot_shares(paper_analysis.tests, "human", ax=ax) is ax
    png, svg = figures.save_figure(figure, tmp_path / "plot")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<svg" in svg.read_text()[:500]
    with pytest.raises(ValueError, match="unknown comparison 'robot'"):
        figures.plot_shares(paper_analysis.tests, "robot")


def test_sentences_say_which_way_and_whether_significantly(paper_analysis):
    sentences = {(t.comparison, t.condition): report.result_sentence(t)
                 for t in paper_analysis.tests}
    assert ("Quixote was judged more humanlike than the baseline agent: 28 of the 38 answers"
            in sentences[("baseline", "C2")])
    assert "the most common was both agents being equally humanlike" in sentences[
        ("human", "C1")]
    assert "the human agent was chosen more often than Quixote, significantly on its own" in \
        sentences[("human", "C3")]
    assert "p = 0.0478" in sentences[("human", "C2")]


def test_not_significant_sentence():
    from analysis.family_of_tests import choice_tests
    from analysis.paper import paper_counts

    counts = paper_counts()
    counts["count"] = [10, 9, 8] + [0] * 15
    test = choice_tests(counts).get("baseline", "C1")
    assert report.result_sentence(test).startswith(
        "Quixote vs Baseline, C1: the answers were not significantly different from uniform")


def test_analyze_paper_writes_report_tables_and_figures(tmp_path, capsys, quick):
    assert main(["analyze", "--paper", "--out", str(tmp_path), *quick]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert {"report.md", "table1.csv", "table2.csv", "table3.csv", "tests.csv", "table1.tex",
            "tests.tex", "shares_baseline.png", "shares_baseline.svg", "shares_human.png",
            "shares_human.svg"} <= names
    text = (tmp_path / "report.md").read_text()
    assert "| Quixote vs Baseline | 32 | 42 | 34 |" in text
    assert "| Condition 1 | 3 | 9 | 21 |" in text
    assert "matches the sums of Tables 2 and 3" in text
    assert "in 6 of 6 tests" in text
    assert "skipped (positions unknown" in text
    assert "skewed" not in text
    assert text.count("was judged more humanlike than") == 3
    assert text.count("was chosen more often than") == 2
    assert "| 1 | Human | +1.11 |" in text and "![ranking.png](ranking.png)" in text
    assert {"ranking.png", "ranking.csv", "participant_tests.csv"} <= names
    latex = (tmp_path / "table2.tex").read_text()
    assert r"Condition 2 & 28 & 10 & 4 \\" in latex and r"\toprule" in latex
    assert r"Cohen's w" in (tmp_path / "tests.tex").read_text()
    assert "report.md" in capsys.readouterr().out


def test_analyze_paper_json_is_the_contract(capsys, quick):
    assert main(["analyze", "--paper", "--json", *quick]) == 0
    document = json.loads(capsys.readouterr().out)
    tests = document["tests"]
    assert [(t["comparison"], t["condition"]) for t in tests] == [
        (c, k) for c in ("baseline", "human") for k in ("C1", "C2", "C3")]
    assert tests[0]["counts"] == {"quixote": 23, "other": 2, "both": 7}
    assert [f"{t['pvalue']:.3g}" for t in tests] == [
        "1.26e-05", "1.45e-05", "7.06e-05", "0.000483", "0.0478", "0.00326"]
    assert all(isinstance(t["statistic"], float) for t in tests)
    assert document["evaluations"] == 199 and document["participants"] == 83


def test_analyze_responses_file(export_csv, capsys, quick):
    assert main(["analyze", "--responses", str(export_csv), "--json", *quick]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["evaluations"] == 199 and document["preview_left_out"] == 2
    assert document["tests"][3]["counts"] == {"quixote": 3, "other": 9, "both": 21}
    everything = document["order_effect"][0]
    assert everything["scope"] == "all" and everything["pvalue"] is not None
    assert everything["first"] + everything["second"] + everything["ties"] == 199


def test_analyze_database(tmp_path, rows, capsys, quick):
    import sqlalchemy as sa

    url = f"sqlite:///{tmp_path / 'study.db'}"
    engine = sa.create_engine(url)
    with engine.begin() as connection:
        connection.execute(sa.text("CREATE TABLE answers_export (answer_id TEXT, "
                                   "participant TEXT, condition TEXT, comparison TEXT, "
                                   "choice TEXT)"))
        connection.execute(sa.text("INSERT INTO answers_export VALUES (:answer_id, "
                                   ":participant, :condition, :comparison, :choice)"),
                           [{k: r[k] for k in ("answer_id", "participant", "condition",
                                               "comparison", "choice")} for r in rows[:-2]])
    engine.dispose()
    assert main(["analyze", "--db", url, *quick]) == 0
    out = capsys.readouterr().out
    assert "| Quixote vs Human | 33 | 25 | 33 |" in out
    assert "Answers counted: 199 from 67 participants." in out  # 67: the fixture's seats


def test_analyze_refuses_bad_input_cleanly(tmp_path, capsys, write_export, rows):
    rows[0]["condition"] = "C7"
    path = tmp_path / "bad.csv"
    write_export(path, rows)
    assert main(["analyze", "--responses", str(path)]) == 2
    assert "unknown condition 'C7'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["analyze", "--paper", "--db", "sqlite://"])


def test_power_with_assumed_shares(capsys):
    assert main(["power", "--shares", "0.7,0.1,0.2", "--max-answers", "40", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    (cell,) = document["cells"]
    assert 5 <= cell["answers"] <= 20 and cell["power"] >= 0.8
    assert cell["answers_holm"] == cell["answers"]  # one claim: Holm changes nothing
    assert document["participants"] == 2 * document["answers_per_cell"]
    assert 0.8 <= document["every_claim"] <= 1


def test_power_near_one_is_printed_as_what_it_is(capsys):
    assert main(["power", "--shares", "0.7,0.1,0.2", "--power", "0.99999999"]) == 0
    out = capsys.readouterr().out
    assert "target power 0.99999999 at alpha 0.05" in out
    assert "stays above 0.99999999 (" in out
    assert "98 answers" in out and "at the plan's size, power > 0.999, after Holm" in out
    assert "power 1.000" not in out


def test_power_plans_the_papers_claims(capsys):
    assert main(["power", "--paper-shares", "--max-answers", "70", "--simulations", "500"]) == 0
    out = capsys.readouterr().out
    assert out.count("  shares ") == 6 and "the paper's observed shares" in out
    assert "human C2  shares 0.12/0.52/0.36: 36 answers (at Holm's alpha/6: 53)" in out
    assert "human C1  shares 0.09/0.27/0.64: 20 answers" in out
    assert "Plan: 53 answers per cell, 106 participants" in out
    assert main(["power", "--shares", "0.5,0.5"]) == 2
    assert "--shares '0.5,0.5': expected three numbers" in capsys.readouterr().err


def test_power_defaults_to_conservative_shares(capsys):
    assert main(["power", "--max-answers", "60", "--simulations", "200", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["shares_rule"].startswith("conservative")
    human_c2 = next(c for c in document["cells"] if (c["comparison"], c["condition"])
                    == ("human", "C2"))
    assert human_c2["shares"] == pytest.approx([(3 / 25 + 1 / 3) / 2, (13 / 25 + 1 / 3) / 2,
                                                (9 / 25 + 1 / 3) / 2])
    # halving the effect needs far more answers than 60 for this cell
    assert human_c2["answers"] is None and document["answers_per_cell"] is None


def test_a_fourth_comparison_agent_gets_its_tables_tests_and_rank(monkeypatch, tmp_path):
    """A study with more agents (here ``locality``): nothing assumes baseline and human."""
    import importlib

    import pandas as pd

    from analysis import answers_schema
    from analysis.loading import validate_answers

    agents = ("baseline", "human", "locality")
    for name in ("answers_schema", "tables", "loading", "family_of_tests", "order_effect",
                 "power", "figures", "report", "study_analysis"):
        module = importlib.import_module(f"analysis.{name}")
        if hasattr(module, "COMPARISONS"):
            monkeypatch.setattr(module, "COMPARISONS", agents)
    assert agents == answers_schema.COMPARISONS
    rng = np.random.default_rng(0)
    choices = {"baseline": [0.7, 0.1, 0.2], "human": [0.2, 0.5, 0.3], "locality": [0.3, 0.3, 0.4]}
    rows = [{"answer_id": f"a{p}{c}", "participant": f"p{p}", "condition": c,
             "comparison": agents[(p + i) % 3],
             "choice": rng.choice(["quixote", "other", "both"], p=choices[agents[(p + i) % 3]])}
            for p in range(90) for i, c in enumerate(("C1", "C2", "C3"))]
    result = study_analysis.analyze_answers(validate_answers(pd.DataFrame(rows)), "simulated",
                                            settings=QUICK)
    assert len(result.tests) == 9 and {a.agent for a in result.ranking} == {"quixote", *agents}
    assert result.ranking.agents[-1].agent == "baseline"
    names = {p.name for p in report.write_report(result, tmp_path)}
    assert {"choices_locality.csv", "choices_locality.tex", "shares_locality.png"} <= names
    text = (tmp_path / "report.md").read_text()
    assert "## Quixote vs Locality" in text and "Quixote vs Locality, C3: " in text
