"""The live report in the researcher's view: what ``quixote analyze`` would write now.

``/researcher/analysis`` shows, refreshing itself, the report of the answers stored so far
(preview sessions left out): Tables 1-3, the tests with their plain-language verdicts, the
tests that match the claims, the ranking of every agent and the figures, and each cell's
progress towards the power plan's number of answers.

The analysis is the analysis package's own (:func:`analysis.study_analysis.analyze_answers`
on the same rows as the answers export, with the settings file of ``quixote analyze``),
made by :class:`~study_server.services.live_report.LiveReports`: only when the stored
answers change, and with ``LIVE_REPORT_BACKGROUND`` (``quixote serve`` sets it) in the
background as they arrive, checked every ``LIVE_REPORT_INTERVAL`` seconds (default 10) from
the researcher's first request on (a login, the overview), so that a visit reads a report
already made. The power plan (``quixote power``'s conservative
default) is made once, unless the ``POWER_PLAN`` setting gives one (a dict of answers per
``(comparison, condition)``, or the path of a ``quixote power --json`` file).
``ANALYSIS_SETTINGS`` names another settings file; ``LIVE_REFRESH_SECONDS`` (default 10)
sets how often the page re-reads the report.
"""

from __future__ import annotations

from typing import Any

from flask import Blueprint, Flask, abort, current_app, jsonify, render_template

from study_server.routes.context import journey, researcher_only
from study_server.routes.svg_pictures import svg_response
from study_server.services.live_report import LiveReports, Report

__all__ = ["bp", "reports"]

bp = Blueprint("live_analysis", __name__, url_prefix="/researcher/analysis")
RESEARCHER_BLUEPRINT = "researcher"
"""The researcher's pages' blueprint (:mod:`study_server.routes.researcher`), whose first
request starts the background reports."""

_STATE = "quixote_live_reports"
"""Key of this view's reports in ``app.extensions``."""


def _settings_of(app: Flask):
    def settings():
        # the analysis (pandas, scipy.stats) loads with the first report, not with the server
        from analysis.settings import load_settings

        return load_settings(app.config.get("ANALYSIS_SETTINGS"))

    return settings


@bp.record_once
def _new_reports(state) -> None:
    app = state.app
    app.extensions[_STATE] = LiveReports(
        app.extensions["quixote"].engine, _settings_of(app), lambda: app.config.get("POWER_PLAN"),
        interval=float(app.config.get("LIVE_REPORT_INTERVAL", 10)))
    if app.config.get("LIVE_REPORT_BACKGROUND", False):
        # At the researcher's first request, not now: a process that only checks the
        # application (as granian's parent does) never starts it, and a study nobody is
        # watching spends no CPU on reports while its participants answer.
        for blueprint in (RESEARCHER_BLUEPRINT, bp.name):
            app.before_request_funcs.setdefault(blueprint, []).append(_start_background)


def _start_background() -> None:
    kept = reports()
    if not kept.running():
        kept.start()


def reports() -> LiveReports:
    """This application's live reports."""
    return current_app.extensions[_STATE]


def _progress(report: Report) -> list[dict[str, Any]]:
    plan = reports().plan()
    design = journey().design
    counted = {}
    if report.analysis is not None:
        totals = report.analysis.counts.groupby(["comparison", "condition"])["count"].sum()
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


def _fragment() -> str:
    report = reports().report()
    behind = reports().key()[0] - report.key[0] if reports().running() else 0
    return render_template("researcher_analysis_fragment.html", analysis=report.analysis,
                           error=report.error, progress=_progress(report),
                           version=report.key[0], warnings=report.warnings, behind=behind,
                           figures=list(report.figures), **report.sections)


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
    report = reports().report()
    return jsonify(progress=_progress(report), error=report.error,
                   warnings=list(report.warnings), answers=report.key[0],
                   analysis=None if report.analysis is None else report.analysis.to_json())


@bp.get("/figure/<name>.svg")
@researcher_only
def figure(name: str):
    """One figure of the latest report, as SVG (the page adds ``?v=`` the answers it was
    made from, so that each report's figures have addresses of their own)."""
    report = reports().report()
    if report.analysis is None:
        abort(404, description="no answers yet: no figures")
    if name not in report.figures:
        abort(404, description=f"no figure {name!r}; expected one of {list(report.figures)!r}")
    return svg_response(report.figures[name])
