"""The researcher's view, behind a token: live Table 1, participants and their states,
exports (CSV and JSON in the analysis's columns) and the preview walk-through.

The token is presented once at ``/researcher/login``, typed into the form and sent in the
POST body (never in a URL, which browser history and proxy logs keep: a ``token`` in the
query string is refused), which marks the browser session for
``RESEARCHER_SESSION_LIFETIME`` (8 hours by default) or until ``POST /researcher/logout``, or
on every request as ``Authorization: Bearer <token>`` (scripts:
:mod:`study_server.routes.context`). The login is a session kept on the server
(:mod:`study_server.services.researcher_sessions`): logging out ends it for every copy of
the cookie. The server never prints the token: ``quixote serve`` says where it is.
"""

from __future__ import annotations

from flask import (
    Blueprint,
    Response,
    abort,
    current_app,
    jsonify,
    redirect,
    render_template,
    request,
    session,
    url_for,
)

from study_server.phases.comparisons.answer_tables import live_table1
from study_server.phases.comparisons.storage import (
    answer_rows,
    answers_csv,
    answers_json,
    participant_rows,
)
from study_server.routes.context import (
    RESEARCHER_SESSION,
    journey,
    researcher_only,
    researcher_sessions,
)
from study_server.routes.security import csrf_token, require_csrf
from study_server.services.keys import tokens_match
from study_server.storage.db import read_transaction

__all__ = ["bp"]

bp = Blueprint("researcher", __name__, url_prefix="/researcher")


@bp.route("/login", methods=["GET", "POST"])
def login():
    """Present the token once, in the form's POST body; the browser session is then the
    researcher's until it expires or they log out."""
    if "token" in request.args:  # refused unread: not even compared with the token
        abort(400, description="the researcher token is not accepted in a URL (browser "
                               "history and proxy logs keep it); type it into the login "
                               "form, which sends it in the request body")
    if request.method == "GET":
        return render_template("login.html", design=journey().design, csrf=csrf_token())
    require_csrf()
    token = current_app.config["RESEARCHER_TOKEN"]
    if not tokens_match(request.form.get("token"), token):
        abort(403, description="wrong or missing researcher token")
    session.clear()
    session[RESEARCHER_SESSION] = researcher_sessions().open(token)
    csrf_token()
    return redirect(url_for(".overview"), 303)


@bp.post("/logout")
def logout():
    """End the researcher's session, on the server: a copy of the cookie opens nothing."""
    require_csrf()
    researcher_sessions().close(session.get(RESEARCHER_SESSION))
    session.clear()
    return redirect(url_for(".login"), 303)


@bp.get("/")
@researcher_only
def overview():
    """Table 1, the participants, the export links and the preview button."""
    design = journey().design
    with read_transaction(journey().engine) as connection:
        table = live_table1(connection, design.comparison_agents, design.conditions)
        people = participant_rows(connection, design.abandon_after_minutes)
    links = [(label, url_for(endpoint)) for phase in journey().phases
             for label, endpoint in phase.researcher_links]
    return render_template("researcher.html", design=design, table=table, people=people,
                           links=links, csrf=csrf_token())


@bp.get("/table1.json")
@researcher_only
def table1_json():
    """Answers per comparison agent x condition (preview sessions excluded)."""
    with read_transaction(journey().engine) as connection:
        design = journey().design
        return jsonify(live_table1(connection, design.comparison_agents, design.conditions))


@bp.get("/participants.json")
@researcher_only
def participants_json():
    """Every session and its state."""
    with read_transaction(journey().engine) as connection:
        return jsonify(participants=participant_rows(
            connection, journey().design.abandon_after_minutes))


_EXPORTS = {"csv": (answers_csv, "text/csv"), "json": (answers_json, "application/json")}


@bp.get("/answers.<kind>")
@researcher_only
def answers_export(kind: str):
    """All answers as CSV or as a JSON array of objects, in the analysis's columns
    (``preview`` marks the researcher's walk-throughs)."""
    if kind not in _EXPORTS:
        abort(404, description=f"no export {kind!r}; expected answers.csv or answers.json")
    write, mimetype = _EXPORTS[kind]
    with read_transaction(journey().engine) as connection:
        rows = answer_rows(connection)
    return Response(write(rows), mimetype=mimetype, headers={
        "Content-Disposition": f'attachment; filename="answers.{kind}"'})


@bp.post("/preview")
@researcher_only
def preview():
    """Walk the study as a participant would; the answers are marked and do not count."""
    require_csrf()
    session_id = journey().enter(preview=True)
    session["sid"] = session_id
    return redirect(url_for("participant.study"), 303)
