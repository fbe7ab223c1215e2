"""What every blueprint reads of a request: the study's journey, the participant's session,
the JSON body, and whether the researcher sent it; and the one JSON form of a refused step.

The researcher's token comes from ``QUIXOTE_RESEARCHER_TOKEN`` or the instance folder's
``researcher_token``; it is presented once at ``/researcher/login``
(:mod:`study_server.routes.researcher`), which opens a session kept on the server
(:mod:`study_server.services.researcher_sessions`; the cookie carries its id) until logout,
expiry or a change of token, or on every request as ``Authorization: Bearer <token>``
(scripts), and always compared in constant time (:func:`study_server.services.keys.
tokens_match`).
"""

from __future__ import annotations

import math
from functools import wraps
from typing import Any

from flask import Flask, abort, current_app, g, jsonify, request, session

from study_server.services.journey import Journey
from study_server.services.keys import tokens_match
from study_server.services.refusal import Refused
from study_server.services.researcher_sessions import ResearcherSessions

__all__ = ["RESEARCHER_SESSION", "bearer_token_given", "install_refusals", "journey",
           "json_body", "researcher_authorised", "researcher_only", "researcher_sessions",
           "session_id"]

RESEARCHER_SESSION = "researcher_session"
"""Key of the researcher's session id in the browser's signed cookie."""


def journey() -> Journey:
    """The study's journey, for this request."""
    if "journey" not in g:
        g.journey = current_app.extensions["quixote"]
    return g.journey


def researcher_sessions() -> ResearcherSessions:
    """The study's researcher sessions."""
    return current_app.extensions["quixote_researchers"]


def session_id() -> str:
    """The participant's session, or 400 when the browser has none."""
    given = session.get("sid")
    if not isinstance(given, str):
        abort(400, description="no study session in this browser; open the study link")
    return given


def json_body() -> dict[str, Any]:
    """The request's JSON object, or 400."""
    body = request.get_json(silent=True)
    if not request.is_json or not isinstance(body, dict):
        abort(400, description="the body must be a JSON object (Content-Type: "
                               "application/json)")
    return body


def bearer_token_given() -> bool:
    """A script's request: the researcher's token in the ``Authorization`` header (no
    cookie, so no cross-site forgery)."""
    scheme, _, given = request.headers.get("Authorization", "").partition(" ")
    return scheme == "Bearer" and tokens_match(given, current_app.config["RESEARCHER_TOKEN"])


def researcher_authorised() -> bool:
    """Whether the request comes from the researcher (a session open on the server, or the
    bearer token)."""
    return researcher_sessions().is_open(session.get(RESEARCHER_SESSION),
                                         current_app.config["RESEARCHER_TOKEN"]) \
        or bearer_token_given()


def researcher_only(view):
    """403 unless the request comes from the researcher."""
    @wraps(view)
    def guarded(*args, **kwargs):
        if not researcher_authorised():
            abort(403, description="researcher token required (open the researcher URL)")
        return view(*args, **kwargs)
    return guarded


def _refused(error: Refused):
    if error.retry_after is None:
        return jsonify(error=error.message, status=error.status), error.status
    # Retry-After is whole seconds; the body says exactly when
    return (jsonify(error=error.message, status=error.status, retry_after=error.retry_after),
            error.status, {"Retry-After": str(max(1, math.ceil(error.retry_after)))})


def install_refusals(app: Flask) -> None:
    """A refused step (:class:`~study_server.services.refusal.Refused`), from any route, is
    its status with ``{"error": why, "status": n}`` (and ``"retry_after": seconds`` with a
    ``Retry-After`` header, for a request that came too soon)."""
    app.register_error_handler(Refused, _refused)
