"""A study comparing Quixote with more agents than the paper's two: the analysis follows the
agents found in the answers (a table, tests and a rank for each) and refuses a name no study
design may give."""

from __future__ import annotations

import itertools
import json

import pytest
from scipy import stats

from analysis.answers_schema import is_comparison_agent, study_comparisons
from analysis.loading import load_answers
from analysis.settings import AnalysisSettings
from analysis.study_analysis import analyze_answers
from analysis.tables import as_printed, comparisons_of, table1
from quixote.cli import main

QUICK = AnalysisSettings(bootstrap=100, permutations=500)
EXTRA = {  # condition: (quixote, other, both) of one further comparison agent
    "C1": (10, 4, 6), "C2": (5, 9, 6), "C3": (12, 3, 5),
}
BUTTON = {(1, "quixote"): "first", (1, "other"): "second", (2, "quixote"): "second",
          (2, "other"): "first"}
PAPER_PVALUES = ["1.26e-05", "1.45e-05", "7.06e-05", "0.000483", "0.0478", "0.00326"]


def agent_rows(agent: str, template: dict[str, object]) -> list[dict[str, object]]:
    """:data:`EXTRA`'s answers against ``agent``, by participants of their own."""
    rows, serial = [], itertools.count(1)
    for condition, counts in EXTRA.items():
        seat = itertools.count(1)
        for choice, count in zip(("quixote", "other", "both"), counts, strict=True):
            for _ in range(count):
                number = next(serial)
                position = 1 + number % 2
                rows.append(dict(template, answer_id=f"{agent}-{number}",
                                 participant=f"{agent}-p{next(seat)}", condition=condition,
                                 comparison=agent, choice=choice, quixote_position=position,
                                 answer="both" if choice == "both"
                                 else BUTTON[(position, choice)]))
    return rows


@pytest.fixture
def study_csv(tmp_path, rows, write_export):
    """The paper's answers plus answers against ``agent``, as a CSV export."""
    def write(*agents: str):
        path = tmp_path / "study.csv"
        write_export(path, rows + [r for a in agents for r in agent_rows(a, rows[0])])
        return path
    return write


def test_the_name_rule_is_the_study_designs():
    from study_server import design

    assert design.COMPARISON_AGENTS == ("baseline", "human", "locality", "human-played")
    for name in ("locality", "human-played", "wb-rooms2", "human"):
        assert is_comparison_agent(name)
    for name in ("localty", "wb-", "WB-rooms", "quixote", "wb-" + "x" * 14, 3):
        assert not is_comparison_agent(name)
    assert study_comparisons(["wb-a", "locality", "human"]) == (
        "baseline", "human", "locality", "wb-a")


@pytest.mark.parametrize("agent", ["locality", "wb-rooms"])
def test_a_further_agent_gets_its_table_tests_and_rank(study_csv, agent):
    answers = load_answers(study_csv(agent))
    analysis = analyze_answers(answers, source="study", settings=QUICK)
    assert comparisons_of(analysis.counts) == ("baseline", "human", agent)
    printed = as_printed(table1(analysis.counts))
    assert list(printed.index) == ["Quixote vs Human", "Quixote vs Baseline",
                                   f"Quixote vs {agent.replace('-', ' ').title()}"]
    assert printed.iloc[2].tolist() == [sum(c) for c in EXTRA.values()]
    cells = [(t.comparison, t.condition) for t in analysis.tests]
    assert cells == [(c, k) for c in ("baseline", "human", agent) for k in ("C1", "C2", "C3")]
    # the paper's six raw p-values do not move; Holm now corrects over nine tests
    assert [f"{t.chisquare.pvalue:.3g}" for t in analysis.tests][:6] == PAPER_PVALUES
    for condition, observed in EXTRA.items():
        test = analysis.tests.get(agent, condition)
        expected = stats.chisquare(observed)
        assert test.chisquare.statistic == pytest.approx(expected.statistic, rel=1e-12)
        assert test.chisquare.pvalue == pytest.approx(expected.pvalue, rel=1e-12)
    assert {a.agent for a in analysis.ranking} == {"quixote", "baseline", "human", agent}
    assert agent in [t.scope for t in analysis.participant_tests]
    assert agent in [e.scope for e in analysis.order_effects]


def test_the_command_writes_the_further_agents_outputs(study_csv, tmp_path, capsys):
    settings = tmp_path / "quick.toml"
    settings.write_text("[ranking]\nbootstrap = 100\n[participants]\npermutations = 500\n")
    out = tmp_path / "out"
    path = study_csv("locality", "wb-rooms")
    assert main(["analyze", "--responses", str(path), "--out", str(out), "--json",
                 "--settings", str(settings)]) == 0
    document = json.loads(capsys.readouterr().out)
    assert [t["comparison"] for t in document["tests"]][6:] == ["locality"] * 3 + ["wb-rooms"] * 3
    assert {r["agent"] for r in document["ranking"]} == {
        "quixote", "baseline", "human", "locality", "wb-rooms"}
    for name in ("choices_locality.csv", "choices_wb-rooms.tex", "shares_locality.png",
                 "shares_wb-rooms.svg", "table2.csv", "table3.tex"):
        assert (out / name).is_file(), name
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "## Quixote vs Locality" in report and "## Quixote vs Wb Rooms" in report
    assert "| Quixote vs Locality | 20 | 20 | 20 |" in report


def test_a_typo_agent_is_refused_with_file_line_and_field(study_csv, rows, capsys):
    rows[4]["comparison"] = "localty"
    path = study_csv()
    with pytest.raises(ValueError) as error:
        load_answers(path)
    assert str(error.value).startswith(
        f"{path}, line 6: row 5 (answer_id 'a5'): unknown comparison agent 'localty'; "
        "expected one of baseline, human, locality, human-played or an agent published "
        "from the workbench (wb-<name>)")
    assert main(["analyze", "--responses", str(path)]) == 2
    err = capsys.readouterr().err
    assert "line 6" in err and "'localty'" in err and "Traceback" not in err


def test_four_answers_against_a_further_agent_leave_the_intervals_not_estimable(
        tmp_path, rows, write_export, capsys):
    """Quixote chosen three times over ``locality`` and once not: a resample that misses the
    one loss (about 37% of them) or every win has no finite strengths."""
    four = []
    for number, (condition, choice) in enumerate(
            [("C1", "quixote"), ("C2", "quixote"), ("C3", "quixote"), ("C1", "other")]):
        position = 1 + number % 2
        four.append(dict(rows[0], answer_id=f"loc-{number}", participant=f"loc-p{number}",
                         condition=condition, comparison="locality", choice=choice,
                         quixote_position=position, answer=BUTTON[(position, choice)]))
    path = tmp_path / "four.csv"
    write_export(path, rows + four)
    settings = tmp_path / "quick.toml"
    settings.write_text("[ranking]\nbootstrap = 200\n[participants]\npermutations = 500\n")
    out = tmp_path / "out"
    assert main(["analyze", "--responses", str(path), "--json", "--out", str(out),
                 "--settings", str(settings)]) == 0
    captured = capsys.readouterr()
    document = json.loads(captured.out)
    assert all(r["ci_low"] is None and r["ci_high"] is None for r in document["ranking"])
    model = document["ranking_model"]
    assert model["identified"] and not model["intervals_estimable"]
    assert 40 <= model["unidentified_resamples"] <= 160  # about 80 of 200 expected
    warning = [line for line in captured.err.splitlines() if "resamples" in line]
    assert len(warning) == 1 and "most often locality, with 4 answers in all" in warning[0]
    assert "the ranking's intervals are not estimable" in warning[0]
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "| 95% interval |" in report and report.count("| not estimable |") == 4
    assert "the intervals are not estimable. More answers against Locality" in report
    assert (out / "ranking.png").is_file()
