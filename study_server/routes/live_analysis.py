"""The live report in the researcher's view: what ``quixote analyze`` would write now.

``/researcher/analysis`` shows, refreshing itself, the report of the answers stored so far
(preview sessions left out): Tables 1-3, the tests with their plain-language verdicts, the
tests that match the claims, the ranking of every agent and the figures, and each cell's
progress towards the power plan's number of answers.

The analysis is the analysis package's own (:func:`analysis.study_analysis.analyze_answers`
on the same rows as the answers export, with the settings file of ``quixote analyze``);
it is recomputed only when the stored answers change. The power plan (``quixote power``'s
conservative default) is computed once, on the first visit, unless the ``POWER_PLAN``
setting gives one (a dict of answers per ``(comparison, condition)``, or the path of a
``quixote power --json`` file). ``ANALYSIS_SETTINGS`` names another settings file;
``LIVE_REFRESH_SECONDS`` (default 10) sets how often the page re-reads the report.

The analysis's tests and figures (scipy, matplotlib: seconds to import) are imported inside
the functions below, at the first live report: a server whose researcher never opens it
never loads them.
"""

from __future__ import annotations

import io
import json
import threading
import warnings
from pathlib import Path
from typing import Any

from flask import Blueprint, abort, current_app, jsonify, render_template
from sqlalchemy import func, select

from study_server.phases.comparisons.answer_tables import answers_frame
from study_server.phases.comparisons.storage import answer_rows, answers
from study_server.routes.context import journey, researcher_only
from study_server.routes.svg_pictures import svg_response
from study_server.storage.db import read_transaction

__all__ = ["bp"]

bp = Blueprint("live_analysis", __name__, url_prefix="/researcher/analysis")

_STATE = "quixote_live_analysis"
"""Key of this view's per-application cache in ``app.extensions``."""


@bp.record_once
def _new_state(state) -> None:
    # The lock lets one request at a time recompute the analysis: the others wait and read
    # its result from the cache. It is also what keeps the warnings right, because
    # warnings.catch_warnings changes the process's filters, not the thread's: a second
    # recording begun inside the first would take the first's warnings, and the first's end
    # would restore the filters under the second.
    state.app.extensions[_STATE] = {"lock": threading.Lock()}


def _cache() -> dict[str, Any]:
    return current_app.extensions[_STATE]


def _settings():
    from analysis.settings import load_settings

    return load_settings(current_app.config.get("ANALYSIS_SETTINGS"))


def _plan() -> dict[tuple[str, str], int | None]:
    """Answers per cell the power plan asks for (computed once per application)."""
    cache = _cache()
    if "plan" not in cache:
        given = current_app.config.get("POWER_PLAN")
        if isinstance(given, str | Path):
            document = json.loads(Path(given).read_text(encoding="utf-8"))
            given = {(c["comparison"], c["condition"]): document["answers_per_cell"]
                     for c in document["cells"]}
        if given is None:
            from analysis.paper import paper_counts
            from analysis.power import conservative_shares, paper_shares, plan_study

            settings = _settings()
            shares = conservative_shares(paper_shares(paper_counts()),
                                         settings.shrink_towards_uniform)
            plan = plan_study([(r.comparison, r.condition, (r.quixote, r.other, r.both))
                               for r in shares.itertuples(index=False)],
                              settings.target_power, settings.alpha, max_n=300,
                              exact_up_to=settings.exact_up_to,
                              simulations=settings.simulations, seed=settings.power_seed)
            given = {(c.comparison, c.condition): plan.answers_per_cell for c in plan.cells}
        cache["plan"] = dict(given)
    return cache["plan"]


def _analysis():
    """The current analysis (``None`` before the first answer that counts), the refusal if
    there is none, the key of the answers it was made from, and its warnings (one line
    each)."""
    cache = _cache()
    with cache["lock"]:
        with read_transaction(journey().engine) as connection:
            key = tuple(connection.execute(
                select(func.count(), func.max(answers.c.answered_at))).one())
            if cache.get("key") == key:
                return cache["analysis"], cache["error"], key, cache["warnings"]
            rows = answer_rows(connection)
        result, error, said = _analyse(rows)
        cache.update(key=key, analysis=result, error=error, warnings=said)
    return result, error, key, said


def _analyse(rows):
    """``analyze_answers`` on the export's rows: the analysis or the refusal, and the
    warnings it raised (one line each). Call it under the cache's lock (see
    :func:`_new_state`)."""
    from analysis.study_analysis import analyze_answers

    result, error = None, None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = analyze_answers(answers_frame(rows), source="the study database",
                                     settings=_settings())
        except ValueError as refusal:
            error = str(refusal)
    return result, error, list(dict.fromkeys(" ".join(str(w.message).split())
                                             for w in caught))


def _progress(result) -> list[dict[str, Any]]:
    plan = _plan()
    design = journey().design
    counted = {}
    if result is not None:
        totals = result.counts.groupby(["comparison", "condition"])["count"].sum()
        counted = {k: int(v) for k, v in totals.items()}
    cells = []
    for agent in design.comparison_agents:
        for condition in design.conditions:
            target = plan.get((agent, condition))
            n = counted.get((agent, condition), 0)
            cells.append({"comparison": agent, "condition": condition, "answers": n,
                          "planned": target,
                          "share": None if not target else min(1.0, n / target)})
    return cells


def _html_table(frame, index: bool) -> str:
    """A DataFrame as an HTML table without pandas' inline style (the pages' CSP forbids
    inline style)."""
    text = frame.to_html(index=index, border=0, classes="report")
    return text.replace(' style="text-align: right;"', "")


def _fragment() -> str:
    from analysis import report
    from analysis.tables import agent_name, as_printed, choice_table, comparisons_of, table1

    result, error, key, said = _analysis()
    progress = _progress(result)
    context: dict[str, Any] = {"analysis": result, "error": error, "progress": progress,
                               "version": key[0], "warnings": said}
    if result is not None:
        counts = result.counts
        context.update(
            table1=_html_table(as_printed(table1(counts)), index=True),
            choice_tables=[(f"Quixote vs {agent_name(c)}",
                            _html_table(as_printed(choice_table(counts, c), c), index=True))
                           for c in comparisons_of(counts)],
            tests=_html_table(report.results_table(result.tests), index=False),
            claims=_html_table(report.claims_table(result.tests), index=False),
            ranking=_html_table(report.ranking_table(result), index=False),
            sentences=[report.result_sentence(t, result.alpha) for t in result.tests],
            participant_lines=[report.participant_line(t) for t in result.participant_tests],
            figures=[f"shares_{c}" for c in dict.fromkeys(t.comparison for t in result.tests)]
            + ["ranking"])
    return render_template("researcher_analysis_fragment.html", **context)


@bp.get("/")
@researcher_only
def page():
    """The live report page; its script re-reads the fragment every few seconds."""
    return render_template("researcher_analysis.html", design=journey().design,
                           fragment=_fragment(),
                           refresh=current_app.config.get("LIVE_REFRESH_SECONDS", 10))


@bp.get("/fragment")
@researcher_only
def fragment():
    """The report's current content, as an HTML fragment."""
    return _fragment()


@bp.get("/progress.json")
@researcher_only
def progress_json():
    """Each cell's answers so far and the power plan's number, with the analysis's JSON."""
    result, error, _, said = _analysis()
    return jsonify(progress=_progress(result), error=error, warnings=said,
                   analysis=None if result is None else result.to_json())


@bp.get("/figure/<name>.svg")
@researcher_only
def figure(name: str):
    """One figure of the current report, as SVG."""
    from analysis.figures import plot_ranking, plot_shares

    result = _analysis()[0]
    if result is None:
        abort(404, description="no answers yet: no figures")
    if name == "ranking":
        ax = plot_ranking(result.ranking)
    elif name.startswith("shares_") and any(t.comparison == name[7:] for t in result.tests):
        ax = plot_shares(result.tests, name[7:])
    else:
        abort(404, description=f"no figure {name!r}; expected ranking or shares_<agent>")
    buffer = io.StringIO()
    ax.figure.savefig(buffer, format="svg")
    return svg_response(buffer.getvalue())
