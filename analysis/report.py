"""Reports: ``report.md`` (tables, tests, one plain sentence per test), the tables as CSV
and LaTeX, and the figures as PNG and SVG.

Numbers are rounded here and only here, when written. Files written by
:func:`write_report` into the output directory:

- ``report.md``;
- ``table1.csv``, ``table2.csv``, ``table3.csv`` (tidy, one row per cell; a comparison agent
  the paper did not have gets ``choices_<agent>.csv``), ``counts.csv``,
  ``tests.csv`` (every statistic, unrounded), ``order_effect.csv``;
- ``table1.tex``, ``table2.tex``, ``table3.tex``, ``tests.tex`` (booktabs tables laid out
  as the paper prints them);
- ``ranking.csv`` (the Davidson ranking) and ``participant_tests.csv``;
- ``shares_<agent>.png`` / ``.svg`` per comparison agent and ``ranking.png`` / ``.svg``.

Each sentence of the report says only what its test supports: a direction ("judged more
humanlike") only where the exact binomial test among the decisive answers rejects an even
split; "not uniform" where only the chi-square (or, with expected counts under 5, the exact
multinomial) test rejects; "as humanlike as" only where the equivalence test (TOST) does.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from analysis.family_of_tests import ChoiceTest
from analysis.figures import plot_ranking, plot_shares, save_figure
from analysis.order_effect import order_effect_frame
from analysis.participant_tests import ParticipantTest
from analysis.ranking import Ranking
from analysis.study_analysis import StudyAnalysis
from analysis.tables import (
    AGENT_NAMES,
    agent_name,
    as_printed,
    choice_table,
    comparisons_of,
    table1,
)

__all__ = [
    "latex_table",
    "markdown_table",
    "participant_line",
    "render_report",
    "claims_table",
    "ranking_table",
    "result_sentence",
    "results_table",
    "write_report",
]

TABLE_CAPTIONS = {
    "table1": "Number of responses for each comparison and condition.",
    "table2": "Comparison of the Quixote agent and the baseline agent: answers to which agent "
              "was more humanlike.",
    "table3": "Comparison of the Quixote agent and the human agent: answers to which agent "
              "was more humanlike.",
    "tests": "Chi-square goodness of fit against uniform per comparison and condition, with "
             "Holm-corrected and exact multinomial p-values and Cohen's w.",
}
_LATEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
                  "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
                  "^": r"\textasciicircum{}"}


def _p(value: float) -> str:
    return f"{value:.3g}"


def _p_or_dash(value: float | None) -> str:
    return "-" if value is None else _p(value)


def _leaning_phrase(test: ChoiceTest) -> str:
    other = f"the {agent_name(test.comparison).lower()} agent"
    return {"quixote": "the Quixote agent", "other": other,
            "both": "both agents being equally humanlike",
            None: "no single answer (two answers tie for most)"}[test.leaning]


def _uniform_phrase(test: ChoiceTest) -> str:
    n = test.chisquare.n
    if test.small_sample:
        return (f"exact multinomial p = {_p(test.exact_pvalue)}, n = {n}; the expected counts "
                f"are under 5, so not the chi-square p = {_p(test.chisquare.pvalue)}")
    return (f"chi-square({test.chisquare.dof}, n = {n}) = {test.chisquare.statistic:.2f}, "
            f"p = {_p(test.chisquare.pvalue)}")


def _directional_clause(test: ChoiceTest, alpha: float) -> str:
    """The direction, claimed as "judged more humanlike" only when it survives Holm's
    correction over the family's directional tests; otherwise said as what it is."""
    decisive = test.decisive
    other = f"the {agent_name(test.comparison).lower()} agent"
    winner = "Quixote" if decisive.favoured == "quixote" else other
    loser = other if decisive.favoured == "quixote" else "Quixote"
    chosen = max(decisive.quixote, decisive.other)
    holm = test.decisive_holm_pvalue
    counts = (f"{chosen} of the {decisive.decisive} answers that chose one agent chose "
              f"{winner}")
    if holm < alpha:
        return (f"{winner} was judged more humanlike than {loser}: {counts} (exact binomial "
                f"p = {_p(decisive.pvalue)}; p = {_p(holm)} after Holm's correction over the "
                "directional tests)")
    return (f"{winner} was chosen more often than {loser}, significantly on its own but not "
            f"after Holm's correction over the directional tests: {counts} (exact binomial "
            f"p = {_p(decisive.pvalue)}, p = {_p(holm)} after the correction)")


def _equivalence_clause(test: ChoiceTest, alpha: float) -> str:
    equivalence = test.equivalence
    if equivalence.pvalue is None:
        return ""
    other = f"the {agent_name(test.comparison).lower()} agent"
    margin = f"{0.5 - equivalence.margin:.2f}-{0.5 + equivalence.margin:.2f}"
    if equivalence.pvalue < alpha:
        return (f" Quixote and {other} were judged as humanlike as each other: Quixote's "
                f"share of the decisive answers lies within {margin} (equivalence test, "
                f"TOST p = {_p(equivalence.pvalue)}).")
    return (f" This is no evidence that they are as humanlike as each other: the equivalence "
            f"test (Quixote's decisive share within {margin}) has p = "
            f"{_p(equivalence.pvalue)}.")


def result_sentence(test: ChoiceTest, alpha: float = 0.05) -> str:
    """Plain sentences that say only what the supporting test shows.

    Direction only where the exact binomial test among the decisive answers rejects an
    even split; "not uniform" where only the test against uniform (the exact p-value when
    expected counts are under 5) rejects; "as humanlike" only where the equivalence test
    does.

    Examples
    --------
    >>> from analysis.family_of_tests import choice_tests
    >>> from analysis.paper import paper_counts
    >>> result_sentence(choice_tests(paper_counts()).get("baseline", "C1"))[:68]
    'Quixote vs Baseline, C1: Quixote was judged more humanlike than the '
    """
    lead = f"Quixote vs {agent_name(test.comparison)}, {test.condition}: "
    decisive = test.decisive
    uniform_rejected = test.uniform_pvalue < alpha
    top = max(test.chisquare.observed)
    most = ("" if test.leaning is None else f" ({top} of {test.chisquare.n})")
    if decisive.pvalue is not None and decisive.pvalue < alpha:
        uniform = ("the answers were also not uniform" if uniform_rejected
                   else "the answers as a whole were not significantly different from uniform")
        return f"{lead}{_directional_clause(test, alpha)}; {uniform} ({_uniform_phrase(test)})."
    if decisive.decisive == 0:
        split = "no answer chose one agent over the other"
    else:
        split = (f"neither agent was chosen significantly more often by the {decisive.decisive} "
                 f"answers that chose one ({decisive.quixote} Quixote, {decisive.other} "
                 f"{agent_name(test.comparison)}; exact binomial p = {_p(decisive.pvalue)})")
    if uniform_rejected:
        body = (f"the answers were not uniform ({_uniform_phrase(test)}; the most common was "
                f"{_leaning_phrase(test)}{most}), but {split}.")
    else:
        body = (f"the answers were not significantly different from uniform "
                f"({_uniform_phrase(test)}), and {split}.")
    return lead + body + _equivalence_clause(test, alpha)


def results_table(tests: Sequence[ChoiceTest]) -> pd.DataFrame:
    """The tests laid out for reading, numbers formatted (3 significant figures)."""
    return pd.DataFrame([{
        "Comparison": f"Quixote vs {agent_name(t.comparison)}", "Condition": t.condition,
        "n": t.chisquare.n, "Quixote": t.counts["quixote"], "Other": t.counts["other"],
        "Both": t.counts["both"], "chi-square": f"{t.chisquare.statistic:.2f}",
        "p": _p(t.chisquare.pvalue), "p (Holm)": _p(t.holm_pvalue),
        "p (exact)": _p_or_dash(t.exact_pvalue), "Cohen's w": f"{t.cohens_w:.2f}",
    } for t in tests])


def claims_table(tests: Sequence[ChoiceTest]) -> pd.DataFrame:
    """The tests that match the claims: decisive answers and the equivalence test."""
    return pd.DataFrame([{
        "Comparison": f"Quixote vs {agent_name(t.comparison)}", "Condition": t.condition,
        "Quixote": t.decisive.quixote, "Other": t.decisive.other,
        "p (binomial)": _p_or_dash(t.decisive.pvalue),
        "p (binomial, Holm)": _p_or_dash(t.decisive_holm_pvalue),
        f"p (TOST, +-{t.equivalence.margin:g})": _p_or_dash(t.equivalence.pvalue),
    } for t in tests])


def ranking_table(analysis: StudyAnalysis) -> pd.DataFrame:
    """The ranking laid out for reading, strongest agent first."""
    level = f"{analysis.ranking.confidence:.0%}"
    return pd.DataFrame([{
        "Rank": rank, "Agent": agent_name(a.agent), "Log-strength": f"{a.strength:+.2f}",
        f"{level} interval": ("not estimable" if a.ci_low is None or a.ci_high is None
                              else f"[{a.ci_low:+.2f}, {a.ci_high:+.2f}]"),
    } for rank, a in enumerate(analysis.ranking, start=1)])


def _unidentified_resamples_note(ranking: Ranking) -> str:
    """What the resamples without finite strengths did to the intervals ('' if none)."""
    count = ranking.unidentified_resamples
    if not ranking.identified or not count:
        return ""
    agent, unlinked = ranking.unlinked[0]
    what = (f" {count} of the {ranking.bootstrap} resamples ({count / ranking.bootstrap:.0%}) "
            "have no finite strengths: some agent had only wins, only losses or no answers "
            f"in them (most often {agent_name(agent)}, in {unlinked})")
    if ranking.intervals_estimable:
        return f"{what}; each is counted at both ends of the intervals, which are wider for it."
    beyond = (1 - ranking.confidence) / 2
    return (f"{what}, more than the {beyond:.1%} a {ranking.confidence:.0%} interval leaves "
            f"beyond each end: the intervals are not estimable. More answers against "
            f"{agent_name(agent)} would make them so; so would leaving it out.")


def participant_line(test: ParticipantTest) -> str:
    """One Markdown list item on a participant-level test."""
    if test.scope == "order":
        what = "Order effect (chose the first replay vs the second)"
        counts = f"{test.for_count} first, {test.against_count} second"
    else:
        what = f"Quixote vs {agent_name(test.scope)}, all conditions pooled"
        counts = f"{test.for_count} chose Quixote, {test.against_count} {agent_name(test.scope)}"
    if test.skipped:
        return f"- {what}: skipped ({test.skipped})."
    return (f"- {what}: {counts}, from {test.participants} participants; sign-flip "
            f"permutation p = {_p(test.pvalue)}, {test.method}.")


def _intervals_table(tests: Sequence[ChoiceTest]) -> pd.DataFrame:
    rows = []
    for t in tests:
        row = {"Comparison": f"Quixote vs {agent_name(t.comparison)}", "Condition": t.condition}
        for interval in t.intervals:
            column = "Other" if interval.category == "other" else AGENT_NAMES[interval.category]
            row[column] = f"{interval.share:.2f} [{interval.low:.2f}, {interval.high:.2f}]"
        rows.append(row)
    return pd.DataFrame(rows)


def markdown_table(frame: pd.DataFrame, index: bool = False) -> str:
    """A GitHub-flavoured Markdown table of ``frame`` (cells as ``str``)."""
    table = frame.reset_index() if index else frame
    if index and table.columns[0] == "index":
        table = table.rename(columns={"index": ""})
    header = [str(c) for c in table.columns]
    lines = ["| " + " | ".join(header) + " |",
             "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|"]
    lines += ["| " + " | ".join(str(v) for v in row) + " |"
              for row in table.itertuples(index=False)]
    return "\n".join(lines)


def _latex_escape(text: str) -> str:
    return "".join(_LATEX_SPECIAL.get(ch, ch) for ch in text)


def latex_table(frame: pd.DataFrame, caption: str, label: str, index: bool = True) -> str:
    """A booktabs LaTeX table of ``frame``, caption and label included."""
    table = frame.reset_index() if index else frame
    header = [_latex_escape(str(c)) for c in table.columns]
    if index:
        header[0] = ""
    spec = "l" * (2 if "Condition" in frame.columns and not index else 1)
    spec += "r" * (len(header) - len(spec))
    lines = [r"\begin{table}[ht]", r"\centering", rf"\begin{{tabular}}{{{spec}}}", r"\toprule",
             " & ".join(header) + r" \\", r"\midrule"]
    lines += [" & ".join(_latex_escape(str(v)) for v in row) + r" \\"
              for row in table.itertuples(index=False)]
    lines += [r"\bottomrule", r"\end{tabular}", rf"\caption{{{_latex_escape(caption)}}}",
              rf"\label{{{label}}}", r"\end{table}", ""]
    return "\n".join(lines)


def _tidy_tables(analysis: StudyAnalysis) -> dict[str, pd.DataFrame]:
    counts = analysis.counts
    tidy = {"table1": table1(counts)}
    for comparison in comparisons_of(counts):
        tidy[_choice_table_name(comparison)] = choice_table(counts, comparison)
    return tidy


def _choice_table_title(comparison: str) -> str:
    number = {"baseline": "Table 2: ", "human": "Table 3: "}.get(comparison, "")
    return f"{number}Quixote vs {agent_name(comparison)}"


def _choice_table_name(comparison: str) -> str:
    """``table2`` and ``table3`` as the paper numbers them, ``choices_<agent>`` for others."""
    return {"baseline": "table2", "human": "table3"}.get(comparison, f"choices_{comparison}")


def _printed_tables(tidy: dict[str, pd.DataFrame],
                    comparisons: Sequence[str]) -> dict[str, pd.DataFrame]:
    return {"table1": as_printed(tidy["table1"]),
            **{_choice_table_name(c): as_printed(tidy[_choice_table_name(c)], c)
               for c in comparisons}}


def render_report(analysis: StudyAnalysis, figure_names: Sequence[str] = ()) -> str:
    """The Markdown report: source, tables, tests, sentences, order effect, checks."""
    return _render(analysis, _printed_tables(_tidy_tables(analysis),
                                             comparisons_of(analysis.counts)),
                   results_table(analysis.tests), figure_names)


def _render(analysis: StudyAnalysis, printed: dict[str, pd.DataFrame], results: pd.DataFrame,
            figure_names: Sequence[str]) -> str:
    parts = [
        "# Quixote study: analysis of the answers", "",
        f"Source: {analysis.source}. Answers counted: {analysis.evaluations}"
        + (f" from {analysis.participants} participants" if analysis.participants else "")
        + (f"; {analysis.preview_left_out} preview answers left out"
           if analysis.preview_left_out else "") + ".", "",
        "## Table 1: responses per comparison and condition", "",
        markdown_table(printed["table1"], index=True), "",
        *[line for comparison in comparisons_of(analysis.counts) for line in (
            f"## {_choice_table_title(comparison)}", "",
            markdown_table(printed[_choice_table_name(comparison)], index=True), "")],
        "## Tests against uniform (the paper's)", "",
        "Chi-square goodness of fit against the uniform distribution (scipy.stats.chisquare), "
        "per comparison and condition; p (Holm) is corrected over the family of "
        f"{len(analysis.tests)} tests; p (exact) is the exact multinomial p-value (outcomes "
        "ordered by probability; '-' for a cell too large to enumerate, where the chi-square "
        "p-value is read); Cohen's w is the effect size (0.1 small, 0.3 medium, "
        "0.5 large).", "",
        markdown_table(results), "",
        f"Shares of answers with Goodman's simultaneous {analysis.tests.confidence:.0%} "
        "confidence intervals:", "",
        markdown_table(_intervals_table(analysis.tests)), "",
        "## What the tests say", "",
    ]
    parts += [f"- {result_sentence(t, analysis.alpha)}" for t in analysis.tests] + [""]
    parts += ["## Tests that match the claims", "",
              "A direction is a claim about the answers that chose one agent (the decisive "
              "answers, 'both' set aside): the exact two-sided binomial test of an even split, "
              "Holm-corrected over its family. 'As humanlike as' needs the equivalence test: "
              "two one-sided exact binomial tests (TOST) that Quixote's decisive share lies "
              "within 0.5 +- the margin.", "", markdown_table(claims_table(analysis.tests)), ""]
    parts += ["## Ranking of every agent", "",
              "Davidson's model (Bradley-Terry with ties) fitted by maximum likelihood to every "
              "answer; log-strengths sum to zero, and a difference of 1 means the stronger "
              "agent is chosen e = 2.7 times as often among decisive answers. Tie parameter "
              f"{analysis.ranking.fit.tie_parameter:.3f}. Intervals: "
              f"{analysis.ranking.bootstrap} bootstrap resamples of the "
              f"{analysis.ranking.participants} participants"
              + (" (the data do not identify participants: each answer counts as its own)"
                 if analysis.ranking.participants == analysis.evaluations
                 != analysis.participants else "") + "."
              + ("" if analysis.ranking.identified else
                 " Not yet identified: some agent has only wins or only losses, so its "
                 "strength has no finite estimate and the numbers below are where the "
                 "optimiser stopped; read the order only, and no interval is estimable.")
              + _unidentified_resamples_note(analysis.ranking), "",
              markdown_table(ranking_table(analysis)), ""]
    parts += ["## Participants, not answers", "",
              "Participants give up to three answers each and have their own leanings, so "
              "these tests take the participant as the unit: each participant's difference "
              "(answers one way minus the other), tested by flipping whole participants' "
              "signs at random.", ""]
    parts += [participant_line(t) for t in analysis.participant_tests] + [""]
    parts += ["## Order effect (answers pooled)", "",
              "Did participants favour the replay shown first? Answers of 'both' left out; "
              "two-sided exact binomial test against 1/2.", ""]
    for effect in analysis.order_effects:
        scope = "all answers" if effect.scope == "all" else f"Quixote vs {effect.scope}"
        if effect.skipped:
            parts.append(f"- {scope}: skipped ({effect.skipped}).")
        else:
            parts.append(f"- {scope}: {effect.first} chose the first replay, {effect.second} "
                         f"the second ({effect.ties} ties, {effect.unknown} unknown left out); "
                         f"p = {_p(effect.pvalue)}.")
    parts += ["", "## Checks on the data", ""] + [f"- {c}" for c in analysis.checks]
    if any(t.small_sample for t in analysis.tests):
        parts.append("- Some expected counts are under 5: read the exact p-values there.")
    if figure_names:
        parts += ["", "## Figures", ""] + [f"![{name}]({name})" for name in figure_names]
    return "\n".join(parts) + "\n"


def write_report(analysis: StudyAnalysis, out_dir: str | Path) -> list[Path]:
    """Write the report, tables and figures into ``out_dir``; return the paths written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def write(name: str, text: str) -> None:
        path = out / name
        path.write_text(text, encoding="utf-8")
        written.append(path)

    tidy = _tidy_tables(analysis)
    printed = _printed_tables(tidy, comparisons_of(analysis.counts))
    results = results_table(analysis.tests)
    frames = {"counts": analysis.counts, **tidy, "tests": analysis.tests.to_frame(),
              "order_effect": order_effect_frame(analysis.order_effects),
              "ranking": analysis.ranking.to_frame(),
              "participant_tests": pd.DataFrame([vars(t) for t in analysis.participant_tests])}
    for name, frame in frames.items():
        write(f"{name}.csv", frame.to_csv(index=False))
    for name, frame in printed.items():
        caption = TABLE_CAPTIONS.get(name) or (
            f"Comparison of the Quixote agent and the {agent_name(name[8:]).lower()} agent: "
            "answers to which agent was more humanlike.")
        write(f"{name}.tex", latex_table(frame, caption, f"tab:{name}"))
    write("tests.tex", latex_table(results, TABLE_CAPTIONS["tests"], "tab:tests", index=False))
    figures = []
    for comparison in comparisons_of(analysis.counts):
        if not any(t.comparison == comparison for t in analysis.tests):
            continue
        ax = plot_shares(analysis.tests, comparison)
        paths = save_figure(ax.figure, out / f"shares_{comparison}")
        written += paths
        figures.append(paths[0].name)
    ax = plot_ranking(analysis.ranking)
    paths = save_figure(ax.figure, out / "ranking")
    written += paths
    figures.append(paths[0].name)
    write("report.md", _render(analysis, printed, results, figures))
    return written
