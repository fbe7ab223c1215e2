"""The play phase: the participant plays Pharmacy World themself (:mod:`study_server.play`).

State ``playing``. On arrival the play is started and its condition assigned (balanced
across players); the participant walks and acts with the keyboard or touch buttons, every
step applied and stored by the server; the play ends at home with drugs, at the step limit,
or when the player gives up, and that step moves the participant on (to the comparisons
when the play comes first, else to the end). Listed before or after ``comparisons`` in
``[study] phases``, or alone for a play-only study; the paper's default design leaves it out.
Its design section is ``[play]`` (the text above the game, its consent paragraph, the step
limit); it stores the tables ``plays`` and ``play_steps`` (schema version 4); its page is
``play.html`` with ``static/play.js``; its routes are :mod:`study_server.play_routes`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

from study_server.phases import Phase

__all__ = ["PHASE", "PlaySettings", "play_engine"]

_MAX_STEP_LIMIT = 2000


@dataclass(frozen=True)
class PlaySettings:
    """The ``[play]`` section of a design."""

    text: str
    """Shown above the game."""
    consent_text: str
    """Added to the consent text when the design lists the play phase."""
    step_limit: int
    """Most steps of one play (a flood of steps ends the play here)."""


def _text(value: Any) -> bool:
    return isinstance(value, str) and value.strip() != ""


def _step_limit(value: Any) -> bool:
    return (isinstance(value, int) and not isinstance(value, bool)
            and 1 <= value <= _MAX_STEP_LIMIT)


def _settings(values: dict[str, Any]) -> tuple[PlaySettings, list[str]]:
    return PlaySettings(values["play.text"].strip(), values["play.consent_text"].strip(),
                        values["play.step_limit"]), []


@cache
def _world():
    from agents.world_map import load_map

    return load_map()


def play_engine(journey):
    """The play engine of ``journey``'s study (the paper's map, the design's step limit)."""
    from study_server.play import PlayEngine

    settings = journey.design.phase_settings["play"]
    return PlayEngine(_world(), journey, step_limit=settings.step_limit)


def _enter(journey, connection, session) -> None:
    play_engine(journey).start(connection, session.id, bool(session.preview))


def _status(journey, connection, session) -> dict[str, Any]:
    from sqlalchemy import select

    from study_server.schema import plays

    row = connection.execute(select(plays.c.id, plays.c.state, plays.c.steps)
                             .where(plays.c.session_id == session.id)).first()
    return {"play": row.id if row else None, "play_state": row.state if row else None,
            "play_steps": row.steps if row else 0}


def _blueprints():
    from study_server.play_routes import bp

    return (bp,)


PHASE = Phase(
    name="play",
    state="playing",
    template="play.html",
    start_label="Start playing",
    enter=_enter,
    status=_status,
    design_fields={"play": {
        "text": (_text, "a non-empty string"),
        "consent_text": (_text, "a non-empty string"),
        "step_limit": (_step_limit, f"a whole number of steps from 1 to {_MAX_STEP_LIMIT}"),
    }},
    settings=_settings,
    blueprints=_blueprints(),
    researcher_links=(("plays.json (the play phase)", "play.researcher_plays"),),
)
