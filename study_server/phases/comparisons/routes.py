"""The comparisons phase's routes: the JSON a participant's page reaches for each pair.

``GET /api/comparisons/<token>`` (the two redacted replays and how to show them), ``POST
/api/comparisons/<token>/ended`` (``{"replay": 1|2, "watch_seconds": s}``) and ``POST
/api/comparisons/<token>/answer`` (``{"answer": "first"|"second"|"both"}``; 200 only once it
is stored). Everything here is blind: a comparison is named only by its opaque token.
"""

from __future__ import annotations

from flask import Blueprint, jsonify, url_for

from study_server.phases.comparisons.steps import answer, comparison, replay_ended
from study_server.routes.context import journey, json_body, session_id
from study_server.routes.security import require_csrf

__all__ = ["BLUEPRINTS"]

bp = Blueprint("comparisons", __name__, template_folder="templates", static_folder="static",
               static_url_path="/static/comparisons")


@bp.get("/api/comparisons/<token>")
def api_comparison(token: str):
    """The two redacted replays of a comparison and how to show them."""
    return jsonify(comparison(journey(), session_id(), token))


@bp.post("/api/comparisons/<token>/ended")
def api_ended(token: str):
    """The player reports ``{"replay": 1|2, "watch_seconds": s}`` played to the end."""
    require_csrf()
    body = json_body()
    ended = replay_ended(journey(), session_id(), token, body.get("replay"),
                         body.get("watch_seconds"))
    return jsonify(ended=ended)


@bp.post("/api/comparisons/<token>/answer")
def api_answer(token: str):
    """``{"answer": "first"|"second"|"both"}``; 200 only once it is stored."""
    require_csrf()
    body = json_body()
    result = answer(journey(), session_id(), token, body.get("answer"))
    return jsonify({**result, "next": url_for("participant.study")})


BLUEPRINTS = (bp,)
"""The participant's comparison JSON."""
