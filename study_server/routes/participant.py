"""The participant's pages and JSON: what a study participant's browser may reach.

Everything here is blind: a page or response names a comparison only by its opaque
token and carries only the redacted participant view of each replay.

Routes: ``GET /`` (the study link, with Prolific's ``PROLIFIC_PID``, ``STUDY_ID`` and
``SESSION_ID``), ``GET /study`` (the page for the current state, a phase's own in a phase),
``POST /consent``, ``POST /begin``, ``POST /leave`` (forms) and ``GET /api/state`` (JSON);
each phase's JSON is in its package's ``routes``.

A visitor's browser carries the study link's parameters (PROLIFIC_PID already
pseudonymised) in its signed cookie until the consent question is answered; only then is a
session row written. A new browser returns to a session only with its exact Prolific
attempt (PROLIFIC_PID, STUDY_ID and SESSION_ID); any other link is a visitor of its own
(:mod:`study_server.services.joining`).
"""

from __future__ import annotations

import re
from typing import Any

from flask import (
    Blueprint,
    abort,
    current_app,
    jsonify,
    redirect,
    render_template,
    request,
    send_file,
    session,
    url_for,
)

from study_server.routes.context import journey, session_id
from study_server.routes.security import csrf_token, require_csrf
from study_server.services.joining import join, pending_state, returning
from study_server.services.refusal import Refused

__all__ = ["bp"]

bp = Blueprint("participant", __name__)

_PROLIFIC_ID = re.compile(r"[A-Za-z0-9_-]{1,64}")
_PROLIFIC_PARAMETERS = {"PROLIFIC_PID": "pid", "STUDY_ID": "study", "SESSION_ID": "session"}


def _visitor() -> dict[str, Any] | None:
    """The study link's parameters of a visitor who has no session row yet."""
    visitor = session.get("visitor")
    return visitor if isinstance(visitor, dict) else None


@bp.get("/")
def start():
    """The study link: return to a session, or become a visitor (no row until consent)."""
    given = {}
    for parameter, name in _PROLIFIC_PARAMETERS.items():
        value = request.args.get(parameter)
        if value is not None and not _PROLIFIC_ID.fullmatch(value):
            abort(400, description=f"{parameter} {value!r} is not valid; expected 1-64 "
                                   "letters, digits, '-' or '_'")
        given[name] = value
    key = journey().pseudonym("prolific", given["pid"]) if given["pid"] else None
    current = session.get("sid")
    if isinstance(current, str) and journey().exists(current) and (
            key is None or journey().prolific_key(current) == key):
        return redirect(url_for(".study"), 303)  # the same browser resumes
    visitor = _visitor()
    if visitor is not None and current is None and key in (None, visitor.get("pid")):
        return redirect(url_for(".study"), 303)
    found = returning(journey(), key, given["study"], given["session"])
    session.clear()
    if found is not None:
        session["sid"] = found
    else:
        session["visitor"] = {"pid": key, "study": given["study"],
                              "session": given["session"]}
    session.permanent = True
    csrf_token()
    return redirect(url_for(".study"), 303)


def _state() -> dict[str, Any] | None:
    """The participant's state (a visitor's is ``consent``), or None without a session."""
    given = session.get("sid")
    if isinstance(given, str):
        try:
            return journey().state(given)
        except Refused:  # an unknown session
            return None
    return pending_state(journey().design) if _visitor() is not None else None


@bp.get("/study")
def study():
    """The page for the participant's state (a refresh resumes where they were)."""
    state = _state()
    if state is None:  # no session, or an unknown one: start again
        return redirect(url_for(".start"), 303)
    if state["redirect"] and state["code"]:
        return redirect(state["redirect"], 303)
    design, phases = journey().design, journey().phases
    pages = {"consent": "consent.html", "instructions": "instructions.html",
             **{phase.state: phase.template for phase in phases}}
    return render_template(pages.get(state["state"], "done.html"), design=design,
                           state=state, phases=phases, csrf=csrf_token())


def _form_step(step) -> Any:
    require_csrf()
    if not isinstance(session.get("sid"), str) and _visitor() is not None:
        raise Refused(409, "not allowed in state 'consent'; answer the consent question "
                           "first")
    step(session_id())
    return redirect(url_for(".study"), 303)


def _consent(agree: bool) -> None:
    visitor = _visitor()
    if isinstance(session.get("sid"), str) or visitor is None:
        journey().consent(session_id(), agree)
        return
    joined = join(journey(), visitor, agree, request.remote_addr)
    session.pop("visitor")
    session["sid"] = joined


@bp.post("/consent")
def consent():
    """Agree (``choice=agree``) or decline (``choice=decline``)."""
    choice = request.form.get("choice")
    if choice not in ("agree", "decline"):
        require_csrf()
        abort(400, description=f"choice {choice!r} is not valid; expected 'agree' or "
                               "'decline'")
    require_csrf()
    _consent(choice == "agree")
    return redirect(url_for(".study"), 303)


@bp.post("/begin")
def begin():
    """From the instructions to the design's first phase."""
    return _form_step(journey().begin)


@bp.post("/leave")
def leave():
    """End the study now; the early completion code is shown."""
    return _form_step(journey().leave)


@bp.get("/api/state")
def api_state():
    """Where the participant is, as JSON."""
    if not isinstance(session.get("sid"), str) and _visitor() is not None:
        return jsonify(pending_state(journey().design))
    return jsonify(journey().state(session_id()))


@bp.get("/assets/player.js")
def player_script():
    """The replay player shipped by the replays package."""
    return send_file(current_app.config["PLAYER_JS"], mimetype="text/javascript")


@bp.get("/favicon.ico")
def favicon():
    """No icon, said without an error: the pages name none (``<link rel="icon"
    href="data:,">``), but a browser asks for one on any other document it opens (a picture,
    a JSON refusal) and logs a 404 as a failure."""
    return "", 204, {"Cache-Control": "public, max-age=86400"}


@bp.get("/healthz")
def health():
    """A bare endpoint for load balancers (no database)."""
    return "ok\n", 200, {"Content-Type": "text/plain"}
