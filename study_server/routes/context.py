"""What every blueprint reads of a request: the study's journey, the participant's session,
the JSON body, and whether the researcher sent it; and the one JSON form of a refused step.

The researcher's token comes from ``QUIXOTE_RESEARCHER_TOKEN`` or the instance folder's
``researcher_token``; it is presented once at ``/researcher/login``
(:mod:`study_server.routes.researcher`), which marks the browser session for
``RESEARCHER_SESSION_LIFETIME``, or on every request as ``Authorization: Bearer <token>``
(scripts), and always compared in constant time (:func:`study_server.services.keys.
tokens_match`).
"""

from __future__ import annotations

import math
import time
from functools import wraps
from typing import Any

from flask import Flask, abort, current_app, g, jsonify, request, session

from study_server.services.journey import Journey
from study_server.services.keys import tokens_match
from study_server.services.refusal import Refused

__all__ = ["bearer_token_given", "install_refusals", "journey", "json_body",
           "researcher_authorised", "researcher_only", "session_id"]


def journey() -> Journey:
    """The study's journey, for this request."""
    if "journey" not in g:
        g.journey = current_app.extensions["quixote"]
    return g.journey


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
    """Whether the request comes from the researcher (a live login, or the bearer token)."""
    until = session.get("researcher_until")
    if session.get("researcher") is True and isinstance(until, int | float) \
            and time.time() < until:
        return True
    return bearer_token_given()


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
