"""The play phase's steps: entering it starts the play (its condition assigned, balanced
across players) and its part of the participant's state; the play's own steps are its
engine's (:class:`~study_server.phases.play.engine.PlayEngine`), run through the journey."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

from sqlalchemy import Connection, Row, select

from agents.rules import pharmacy_world
from agents.world import World
from agents.world_file import load_world
from study_server.journey_states import PhaseJourney
from study_server.phases.play.engine import PlayEngine
from study_server.phases.play.storage import plays

__all__ = ["enter", "play_engine", "status", "world"]


@cache
def world(path: Path | None = None) -> World:
    """The world of the world file at ``path`` on its own grid (None: Pharmacy World on the
    paper's map), read once."""
    return pharmacy_world() if path is None else load_world(path)


def play_engine(journey: PhaseJourney) -> PlayEngine:
    """The play engine of ``journey``'s study (the design's world, step limit and least
    time between steps)."""
    settings = journey.design.phase_settings["play"]
    return PlayEngine(world(journey.design.world), journey, step_limit=settings.step_limit,
                      min_step_seconds=settings.min_step_seconds)


def enter(journey: PhaseJourney, connection: Connection, session: Row) -> None:
    """Entering the phase: the session's play, started."""
    play_engine(journey).start(connection, session.id, bool(session.preview))


def status(journey: PhaseJourney, connection: Connection, session: Row) -> dict[str, Any]:
    """The phase's part of the participant's state: the play, its state and its steps."""
    row = connection.execute(select(plays.c.id, plays.c.state, plays.c.steps)
                             .where(plays.c.session_id == session.id)).first()
    return {"play": row.id if row else None, "play_state": row.state if row else None,
            "play_steps": row.steps if row else 0}
