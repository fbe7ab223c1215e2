"""The play phase: the participant plays the design's world themself (:mod:`.engine`).

State ``playing``. On arrival the play is started and its condition assigned (balanced
across players); the participant walks and acts with the keyboard or touch buttons, every
step applied and stored by the server in the design's world (``study.world``, default
Pharmacy World); the play ends at the world's goal, at the step limit,
or when the player gives up, and that step moves the participant on (to the comparisons
when the play comes first, else to the end). Listed before or after ``comparisons`` in
``[study] phases``, or alone for a play-only study; the paper's default design leaves it out.
Its design section is ``[play]`` (the text above the game, its consent paragraph, the step
limit, the least time between two steps); it stores the tables ``plays`` and ``play_steps`` (schema version 4, :mod:`.storage`);
its page is ``play/page.html`` with ``static/play.js``, drawn from what the server sends of
the world (:mod:`.world_view`); its steps are :mod:`.steps`, its
routes :mod:`.routes`; ``quixote humans`` (:mod:`.cli`) exports the plays as replays
(:mod:`.export`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from study_server.design_checks import TEXT, whole_number
from study_server.journey_states import Phase

__all__ = ["PHASE", "PlaySettings"]

_MAX_STEP_LIMIT = 2000
_MAX_STEP_SECONDS = 10.0


def _step_seconds(value: Any) -> bool:
    return (isinstance(value, int | float) and not isinstance(value, bool)
            and math.isfinite(value) and 0 <= value <= _MAX_STEP_SECONDS)


@dataclass(frozen=True)
class PlaySettings:
    """The ``[play]`` section of a design."""

    text: str
    """Shown above the game."""
    consent_text: str
    """Added to the consent text when the design lists the play phase."""
    step_limit: int
    """Most steps of one play (a flood of steps ends the play here)."""
    min_step_seconds: float
    """The least time between two steps of a play by the server's clock (the shipped
    design's value and its reason: ``default_study.toml``); 0: no floor."""


def _settings(values: dict[str, Any]) -> tuple[PlaySettings, list[str]]:
    return PlaySettings(values["play.text"].strip(), values["play.consent_text"].strip(),
                        values["play.step_limit"], float(values["play.min_step_seconds"])), []


PHASE = Phase(
    name="play",
    state="playing",
    template="play/page.html",
    start_label="Start playing",
    design_fields={"play": {
        "text": TEXT,
        "consent_text": TEXT,
        "step_limit": whole_number(1, _MAX_STEP_LIMIT, "of steps"),
        "min_step_seconds": (_step_seconds, f"a number of seconds from 0 (no floor) to "
                                            f"{_MAX_STEP_SECONDS:g}"),
    }},
    settings=_settings,
    researcher_links=(("plays.json (the play phase)", "play.researcher_plays"),),
)
