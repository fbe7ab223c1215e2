"""Recording: a rollout of an agent becomes a replay (a dict in the version-1 format).

A rollout is what ``agents.rollout.rollout(policy, condition)`` returns: ``agent``,
``condition``, ``steps`` (each with ``state``, ``label``, ``next_state``, ``events``,
``reward``, ``examination``), ``events``, ``acceptable`` and ``total_return``. Only those
attributes are read, so any object of that shape records.
"""

from __future__ import annotations

from typing import Any

from agents.conditions import parse_condition
from agents.rules import initial_state
from agents.world_map import WorldMap
from quixote import __version__
from replays.replay_format import (
    REPLAY_FORMAT,
    REPLAY_VERSION,
    created_at_now,
    map_record,
    step_record,
    validate_replay,
)

__all__ = ["replay_from_rollout"]


def replay_from_rollout(rollout: Any, world: WorldMap, *, seed: int | None,
                        policy_hash: str | None, settings_hash: str | None = None,
                        created_at: str | None = None) -> dict[str, Any]:
    """The validated replay of ``rollout`` on ``world``.

    ``seed``, ``policy_hash`` (of the Q-table) and ``settings_hash`` (of the training
    settings) identify the learned policy (``None`` for the scripted human); ``created_at``
    defaults to now (or ``SOURCE_DATE_EPOCH``).
    """
    steps = tuple(rollout.steps)
    start = steps[0].state if steps else initial_state(world)
    records = [step_record(0, start)]
    for t, step in enumerate(steps, start=1):
        records.append(step_record(t, step.next_state, step.label, tuple(step.events),
                                   step.reward, step.examination))
    replay = {
        "format": REPLAY_FORMAT,
        "version": REPLAY_VERSION,
        "metadata": {
            "agent": str(rollout.agent),
            "condition": parse_condition(rollout.condition).label,
            "seed": None if seed is None else int(seed),
            "map": map_record(world.text),
            "policy_hash": policy_hash,
            "settings_hash": settings_hash,
            "package_version": __version__,
            "created_at": created_at or created_at_now(),
        },
        "steps": records,
        "summary": {
            "events": list(rollout.events),
            "acceptable": bool(rollout.acceptable),
            "return": float(rollout.total_return),
            "steps": len(steps),
        },
    }
    return validate_replay(replay)
