"""The finished plays of a study database, exported as replays (``quixote humans``).

Every play that ended (at the goal, at the step limit, or given up; a play whose player left
the study early counts as given up) becomes a replay of the ordinary format, re-simulated
from its stored steps in the scenario's world (the design's: :func:`replays.human_plays.replay_of_play`);
the player is named by their pseudonym only. Preview plays (the researcher's walk-throughs)
are left out unless asked for. Each play's entry in ``plays.json`` says how fast its fastest
step came (``fastest_step_seconds``, by the server's clock, from the step before or the
play's start) and whether that is faster than a person acts (``too_fast``: under the
design's ``play.min_step_seconds``, which the server also enforces; a play stored before it
did, or under a lower floor, can be). A play too fast is exported, and left out of what is
made of people's plays unless asked for (:func:`replays.human_plays.played_sequences`,
``quixote humans --include-too-fast``). An entry of a player with a PROLIFIC_PID says how
many sessions that Prolific ID started (``prolific_attempts``: more than 1 for a play from
a repeated Prolific ID, as in the answers export).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sqlalchemy import Engine

from agents.scenario import Scenario
from replays.human_plays import person_agent, replay_of_play, write_plays
from study_server.phases.play.storage import finished_plays

__all__ = ["export_plays"]


def export_plays(engine: Engine, out_dir: str | Path, include_preview: bool = False,
                 scenario=None, created_at: str | None = None,
                 min_step_seconds: float = 0.0) -> dict[str, Any]:
    """Write every finished play as a replay into ``out_dir`` with ``plays.json``; the index.
    A play with a step sooner than ``min_step_seconds`` is marked ``too_fast``."""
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
        fastest = min(play.step_seconds, default=None)
        pace = {"fastest_step_seconds": None if fastest is None else round(fastest, 3),
                "too_fast": fastest is not None and fastest < min_step_seconds,
                "prolific_attempts": play.prolific_attempts}
        try:
            replay = replay_of_play(play.labels, play.condition, agent, scenario,
                                    created_at=created_at)
        except ValueError as error:
            raise ValueError(f"play of {agent} ({play.condition}) is no play of "
                             f"{scenario.world_map.name}: {error}; export it with its "
                             "design (--config DESIGN) or its world (--world FILE)") from None
        items.append((replay, play.outcome, pace))
    return write_plays(items, out_dir)
