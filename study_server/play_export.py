"""The finished plays of a study database, exported as replays (``quixote humans``).

Every play that ended (at home, at the step limit, or given up; a play whose player left
the study early counts as given up) becomes a replay of the ordinary format, re-simulated from its stored steps (:func:`replays.human_plays.replay_of_play`);
the player is named by their pseudonym only. Preview plays (the researcher's walk-throughs)
are left out unless asked for.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, select

from study_server.db import read_transaction
from study_server.play import ENDINGS
from study_server.schema import play_steps, plays, sessions

__all__ = ["StoredPlay", "export_plays", "finished_plays"]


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


def finished_plays(engine: Engine, include_preview: bool = False) -> list[StoredPlay]:
    """Every finished play, oldest first, with its steps' full action labels in order."""
    left = (plays.c.state == "playing") & (sessions.c.state == "ended_early")
    query = (select(plays.c.id, plays.c.condition, plays.c.state, plays.c.preview,
                    sessions.c.participant)
             .join(sessions, sessions.c.id == plays.c.session_id)
             .where(plays.c.state.in_(ENDINGS) | left)
             .order_by(plays.c.started_at, plays.c.id))
    if not include_preview:
        query = query.where(plays.c.preview.is_(False))
    with read_transaction(engine) as connection:
        rows = connection.execute(query).all()
        labels: dict[str, list[str]] = {row.id: [] for row in rows}
        steps = (select(play_steps.c.play_id, play_steps.c.action)
                 .order_by(play_steps.c.play_id, play_steps.c.step))
        for play_id, action in connection.execute(steps):
            if play_id in labels:
                labels[play_id].append(action)
    return [StoredPlay(row.id, row.participant, row.condition,
                       row.state if row.state in ENDINGS else "gave_up",
                       tuple(labels[row.id]), bool(row.preview)) for row in rows]


def export_plays(engine: Engine, out_dir: str | Path, include_preview: bool = False,
                 scenario=None, created_at: str | None = None) -> dict[str, Any]:
    """Write every finished play as a replay into ``out_dir`` with ``plays.json``; the index."""
    from agents.scenario import Scenario
    from replays.human_plays import person_agent, replay_of_play, write_plays

    scenario = scenario or Scenario()
    stored = finished_plays(engine, include_preview)
    seen: dict[str, int] = {}
    items = []
    for play in stored:
        agent = person_agent(play.participant)
        seen[agent] = seen.get(agent, 0) + 1
        if seen[agent] > 1:
            raise ValueError(f"participant {agent} has {seen[agent]} plays; expected one per "
                             "participant")
        items.append((replay_of_play(play.labels, play.condition, agent, scenario,
                                     created_at=created_at), play.outcome))
    return write_plays(items, out_dir)
