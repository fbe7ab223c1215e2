"""The play phase's routes: the JSON a player's browser reaches, and the researcher's view.

``GET /api/play`` (the session's play in the design's world: the map in the replay
player's form with each place's colour, the controls (the world's moves with their steps,
going inside and outside), the state with the actions available here, a frame per step so
far, and the caption of what happened; never the condition), ``POST /api/plays/<play>/steps`` (``{"step": n,
"action": label}``; 200 only once stored), ``POST /api/plays/<play>/give-up``, and
``GET /researcher/plays.json`` (plays per condition and outcome, and every play).
"""

from __future__ import annotations

from flask import Blueprint, jsonify
from sqlalchemy import func, select

from study_server.phases.play.steps import play_engine
from study_server.phases.play.storage import plays
from study_server.routes.context import journey, json_body, researcher_only, session_id
from study_server.routes.security import require_csrf
from study_server.services.refusal import Refused
from study_server.storage.db import read_transaction
from study_server.storage.tables import sessions

__all__ = ["BLUEPRINTS"]

bp = Blueprint("play", __name__, template_folder="templates", static_folder="static",
               static_url_path="/static/play")


@bp.get("/api/play")
def current_play():
    """The session's play (``{"play": null}`` before the play phase), the map and the
    controls."""
    engine = play_engine(journey())
    with read_transaction(journey().engine) as connection:
        view = engine.current(connection, session_id())
    return jsonify({**(view or {"play": None}), "map": engine.map_view(),
                    "controls": engine.controls()})


@bp.post("/api/plays/<play_id>/steps")
def play_step(play_id: str):
    """One step; acknowledged once it is stored."""
    require_csrf()
    body = json_body()
    unknown = sorted(set(body) - {"step", "action"})
    if unknown:
        raise Refused(400, f"unknown field(s) {', '.join(map(repr, unknown))}; expected "
                           "'step' and 'action'")
    return jsonify(play_engine(journey()).step(session_id(), play_id, body.get("step"),
                                               body.get("action")))


@bp.post("/api/plays/<play_id>/give-up")
def give_up(play_id: str):
    """The player stops playing; the play is stored as given up."""
    require_csrf()
    return jsonify(play_engine(journey()).give_up(session_id(), play_id))


@bp.get("/researcher/plays.json")
@researcher_only
def researcher_plays():
    """Plays per condition and outcome (previews apart), and every play with its player."""
    with read_transaction(journey().engine) as connection:
        counts = connection.execute(
            select(plays.c.condition, plays.c.state, plays.c.preview, func.count())
            .group_by(plays.c.condition, plays.c.state, plays.c.preview)).all()
        rows = connection.execute(
            select(plays.c.condition, plays.c.state, plays.c.steps, plays.c.preview,
                   plays.c.started_at, plays.c.ended_at, sessions.c.participant)
            .join(sessions, sessions.c.id == plays.c.session_id)
            .order_by(plays.c.started_at)).all()
    table: dict[str, dict[str, int]] = {}
    for condition, state, preview, n in counts:
        if not preview:
            table.setdefault(condition, {})[state] = n
    return jsonify(counts=table, plays=[{
        "participant": row.participant, "condition": row.condition, "state": row.state,
        "steps": row.steps, "preview": bool(row.preview), "started_at": row.started_at,
        "ended_at": row.ended_at} for row in rows])


BLUEPRINTS = (bp,)
"""The player's JSON and the researcher's ``plays.json``."""
