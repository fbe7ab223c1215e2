"""The play phase's storage: its tables ``plays`` (a participant playing the design's world) and
``play_steps`` (each acknowledged step of a play, once; schema version 4), and the finished
plays read back with the time each step took by the server's clock (for ``quixote
humans``: :mod:`.export`)."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

from sqlalchemy import Boolean, Column, Engine, ForeignKey, Integer, String, Table, select

from study_server.storage.attempts import prolific_attempt_counts
from study_server.storage.db import elapsed_seconds, read_transaction
from study_server.storage.tables import metadata, sessions

__all__ = ["ENDINGS", "StoredPlay", "finished_plays", "play_steps", "plays"]

ENDINGS = ("home", "step_limit", "gave_up")
"""How a play ends (the ``state`` of a finished play)."""

plays = Table(
    "plays", metadata,
    Column("id", String(32), primary_key=True, doc="opaque token naming the play"),
    Column("session_id", String(32), ForeignKey("sessions.id"), nullable=False, unique=True),
    Column("condition", String(2), nullable=False, index=True,
           doc="C1-C3, assigned by the server; fixes the uncertain outcomes"),
    Column("preview", Boolean, nullable=False),
    Column("state", String(16), nullable=False,
           doc="playing, then home (the world's goal), step_limit or gave_up"),
    Column("steps", Integer, nullable=False, doc="acknowledged steps so far"),
    Column("step_limit", Integer, nullable=False),
    Column("world_state", String(64), nullable=False,
           doc="the world state after the last step (the world's state fields as "
               "integers, comma-joined)"),
    Column("started_at", String(32), nullable=False),
    Column("updated_at", String(32), nullable=False),
    Column("ended_at", String(32), nullable=True),
    Column("design_sha256", String(64), nullable=False),
)

play_steps = Table(
    "play_steps", metadata,
    Column("play_id", String(32), ForeignKey("plays.id"), primary_key=True),
    Column("step", Integer, primary_key=True, doc="1-based, the client's step number"),
    Column("action", String(40), nullable=False, doc="the full label, e.g. 'Go inside Bank'"),
    Column("examination", String(8), nullable=True,
           doc="the uncertain outcome, success or failure (the step's action is uncertain)"),
    Column("changed", Boolean, nullable=False),
    Column("world_state", String(64), nullable=False, doc="the world state after the step"),
    Column("stored_at", String(32), nullable=False),
)


@dataclass(frozen=True)
class StoredPlay:
    """A finished play as the database holds it."""

    play_id: str
    participant: str
    """The session's pseudonym (a keyed hash of PROLIFIC_PID, or of the session)."""
    condition: str
    outcome: str
    labels: tuple[str, ...]
    preview: bool
    step_seconds: tuple[float, ...] = ()
    """Per step, the seconds since the step before (the first: since the play started), by
    the server's clock when each was stored."""
    prolific_attempts: int | None = None
    """Sessions its PROLIFIC_PID started (more than 1: a repeated Prolific ID; None: no
    PROLIFIC_PID), :mod:`study_server.storage.attempts`."""


def finished_plays(engine: Engine, include_preview: bool = False) -> list[StoredPlay]:
    """Every finished play, oldest first, with its steps' full action labels in order and
    the time each step took."""
    left = (plays.c.state == "playing") & (sessions.c.state == "ended_early")
    counts = prolific_attempt_counts()
    query = (select(plays.c.id, plays.c.condition, plays.c.state, plays.c.preview,
                    plays.c.started_at, sessions.c.participant, counts.c.attempts)
             .join(sessions, sessions.c.id == plays.c.session_id)
             .outerjoin(counts, counts.c.prolific_key == sessions.c.prolific_key)
             .where(plays.c.state.in_(ENDINGS) | left)
             .order_by(plays.c.started_at, plays.c.id))
    if not include_preview:
        query = query.where(plays.c.preview.is_(False))
    with read_transaction(engine) as connection:
        rows = connection.execute(query).all()
        labels: dict[str, list[str]] = {row.id: [] for row in rows}
        times: dict[str, list[str]] = {row.id: [row.started_at] for row in rows}
        steps = (select(play_steps.c.play_id, play_steps.c.action, play_steps.c.stored_at)
                 .order_by(play_steps.c.play_id, play_steps.c.step))
        for play_id, action, stored_at in connection.execute(steps):
            if play_id in labels:
                labels[play_id].append(action)
                times[play_id].append(stored_at)
    return [StoredPlay(row.id, row.participant, row.condition,
                       row.state if row.state in ENDINGS else "gave_up",
                       tuple(labels[row.id]), bool(row.preview),
                       tuple(elapsed_seconds(*pair) for pair in pairwise(times[row.id])),
                       None if row.attempts is None else int(row.attempts))
            for row in rows]
