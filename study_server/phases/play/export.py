"""The finished plays of a study database, exported as replays (``quixote humans``).

Every play that ended (at home, at the step limit, or given up; a play whose player left
the study early counts as given up) becomes a replay of the ordinary format, re-simulated from its stored steps (:func:`replays.human_plays.replay_of_play`);
the player is named by their pseudonym only. Preview plays (the researcher's walk-throughs)
are left out unless asked for.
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
                 scenario=None, created_at: str | None = None) -> dict[str, Any]:
    """Write every finished play as a replay into ``out_dir`` with ``plays.json``; the index."""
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
