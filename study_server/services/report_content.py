"""What the live report shows of an analysis: its tables as HTML, its sentences, its figures
as SVG, and the power plan its progress is measured against.

The analysis's tests and figures (scipy, matplotlib: seconds to import) are imported inside
the functions below, at the first report: a server that never makes one never loads them.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

__all__ = ["figures", "power_plan", "sections"]


def _html_table(frame, index: bool) -> str:
    """A DataFrame as an HTML table without pandas' inline style (the pages' CSP forbids
    inline style)."""
    text = frame.to_html(index=index, border=0, classes="report")
    return text.replace(' style="text-align: right;"', "")


def sections(result) -> dict[str, Any]:
    """The report's tables (HTML) and sentences of the analysis ``result``."""
    # the analysis (pandas, scipy.stats) loads with the first report, not with the server
    from analysis import report
    from analysis.tables import agent_name, as_printed, choice_table, comparisons_of, table1

    counts = result.counts
    return {
        "table1": _html_table(as_printed(table1(counts)), index=True),
        "choice_tables": [(f"Quixote vs {agent_name(c)}",
                           _html_table(as_printed(choice_table(counts, c), c), index=True))
                          for c in comparisons_of(counts)],
        "tests": _html_table(report.results_table(result.tests), index=False),
        "claims": _html_table(report.claims_table(result.tests), index=False),
        "ranking": _html_table(report.ranking_table(result), index=False),
        "sentences": [report.result_sentence(t, result.alpha) for t in result.tests],
        "participant_lines": [report.participant_line(t) for t in result.participant_tests],
    }


def figures(result) -> dict[str, str]:
    """The report's figures as SVG text, by name: ``shares_<agent>`` per comparison, then
    ``ranking``."""
    # matplotlib only when a picture is drawn
    from analysis.figures import plot_ranking, plot_shares

    axes = {f"shares_{c}": plot_shares(result.tests, c)
            for c in dict.fromkeys(t.comparison for t in result.tests)}
    axes["ranking"] = plot_ranking(result.ranking)
    drawn = {}
    for name, ax in axes.items():
        buffer = io.StringIO()
        ax.figure.savefig(buffer, format="svg")
        drawn[name] = buffer.getvalue()
    return drawn


def power_plan(given, settings) -> dict[tuple[str, str], int | None]:
    """Answers per ``(comparison, condition)`` the power plan asks for: ``given`` (a dict,
    or the path of a ``quixote power --json`` file), else ``quixote power``'s conservative
    default for ``settings``."""
    if isinstance(given, str | Path):
        document = json.loads(Path(given).read_text(encoding="utf-8"))
        given = {(c["comparison"], c["condition"]): document["answers_per_cell"]
                 for c in document["cells"]}
    if given is None:
        # the analysis (pandas, scipy.stats) loads with the first report, not with the server
        from analysis.paper import paper_counts
        from analysis.power import conservative_shares, paper_shares, plan_study

        shares = conservative_shares(paper_shares(paper_counts()),
                                     settings.shrink_towards_uniform)
        plan = plan_study([(r.comparison, r.condition, (r.quixote, r.other, r.both))
                           for r in shares.itertuples(index=False)],
                          settings.target_power, settings.alpha, max_n=300,
                          exact_up_to=settings.exact_up_to,
                          simulations=settings.simulations, seed=settings.power_seed)
        given = {(c.comparison, c.condition): plan.answers_per_cell for c in plan.cells}
    return dict(given)
