"""The play phase's routes: the page and the JSON a player's browser reaches.

``GET /api/play`` (the session's play, or ``{"play": null}``), ``POST /api/play`` (start
it, or return to it), ``POST /api/plays/<play>/steps`` (``{"step": n, "action": label}``;
200 only once stored) and ``POST /api/plays/<play>/give-up``. Each answer carries the map
in the replay player's form, the state (position, building, inventory, the actions available
here) and the caption of what happened; never the condition.
"""

from __future__ import annotations

from typing import Any

from flask import Blueprint, current_app, jsonify

from study_server.db import read_transaction
from study_server.journey import Refused
from study_server.participant import _json_body, _session_id, journey
from study_server.play import PlayEngine
from study_server.security import require_csrf

__all__ = ["ENGINE_KEY", "bp", "play_engine"]

ENGINE_KEY = "quixote_play"
"""Where ``create_app`` keeps the :class:`~study_server.play.PlayEngine`."""

bp = Blueprint("play", __name__)


def play_engine() -> PlayEngine:
    """The study's play engine."""
    return current_app.extensions[ENGINE_KEY]


@bp.errorhandler(Refused)
def _refused(error: Refused):
    return jsonify(error=error.message, status=error.status), error.status


def _allowed(session_id: str) -> dict[str, Any]:
    """The session's state, refused unless the journey is at its play phase."""
    state = journey().state(session_id)
    if not state.get("playing"):
        raise Refused(409, f"not allowed in state {state['state']!r}; the play is open "
                           "only at the study's play phase")
    return state


@bp.get("/api/play")
def current_play():
    """The session's play (null before it started) and the map."""
    session_id = _session_id()
    with read_transaction(journey().engine) as connection:
        view = play_engine().current(connection, session_id)
    return jsonify({**(view or {"play": None}), "map": play_engine().map_view()})


@bp.post("/api/play")
def begin_play():
    """Start the session's play (the condition is assigned now), or return to it."""
    require_csrf()
    session_id = _session_id()
    state = _allowed(session_id)
    view = play_engine().begin(session_id, preview=bool(state["preview"]))
    return jsonify({**view, "map": play_engine().map_view()})


@bp.post("/api/plays/<play_id>/steps")
def play_step(play_id: str):
    """One step; acknowledged once it is stored."""
    require_csrf()
    body = _json_body()
    unknown = sorted(set(body) - {"step", "action"})
    if unknown:
        raise Refused(400, f"unknown field(s) {', '.join(map(repr, unknown))}; expected "
                           "'step' and 'action'")
    return jsonify(play_engine().step(_session_id(), play_id, body.get("step"),
                                      body.get("action")))


@bp.post("/api/plays/<play_id>/give-up")
def give_up(play_id: str):
    """The player stops playing; the play is stored as given up."""
    require_csrf()
    return jsonify(play_engine().give_up(_session_id(), play_id))
