"""Recording: a rollout of an agent becomes a replay (a dict in the version-1 format).

A rollout is what ``agents.rollout.rollout(policy, condition)`` returns: ``agent``,
``condition``, ``steps`` (each with ``state``, ``label``, ``next_state``, ``events``,
``reward``, ``examination``), ``events``, ``acceptable`` and ``total_return``. Only those
attributes are read, so any object of that shape records.
"""

from __future__ import annotations

from typing import Any

from agents.conditions import parse_condition
from agents.package_version import package_version
from agents.rules import initial_state
from agents.world import World
from agents.world_map import WorldMap
from replays.replay_format import (
    REPLAY_FORMAT,
    REPLAY_VERSION,
    created_at_now,
    is_shipped_world,
    map_record,
    step_record,
    validate_replay,
    world_record,
)

__all__ = ["replay_from_rollout"]


def replay_from_rollout(rollout: Any, world: World | WorldMap, *, seed: int | None,
                        policy_hash: str | None, settings_hash: str | None = None,
                        created_at: str | None = None) -> dict[str, Any]:
    """The validated replay of ``rollout`` on ``world`` (another world than the shipped
    Pharmacy World is recorded in ``metadata.world``).

    ``seed``, ``policy_hash`` (of the Q-table) and ``settings_hash`` (of the training
    settings) identify the learned policy (``None`` for the scripted human); ``created_at``
    defaults to now (or ``SOURCE_DATE_EPOCH``).
    """
    steps = tuple(rollout.steps)
    start = steps[0].state if steps else initial_state(world)
    own = None if is_shipped_world(world) else world  # another world records its own
    records = [step_record(0, start, world=own)]
    for t, step in enumerate(steps, start=1):
        records.append(step_record(t, step.next_state, step.label, tuple(step.events),
                                   step.reward, step.examination, world=own))
    metadata = {
        "agent": str(rollout.agent),
        "condition": parse_condition(rollout.condition).label,
        "seed": None if seed is None else int(seed),
        "map": map_record(world.text),
        "policy_hash": policy_hash,
        "settings_hash": settings_hash,
        "package_version": package_version(),
        "created_at": created_at or created_at_now(),
    }
    if own is not None:
        metadata["world"] = world_record(own)
    replay = {
        "format": REPLAY_FORMAT,
        "version": REPLAY_VERSION,
        "metadata": metadata,
        "steps": records,
        "summary": {
            "events": list(rollout.events),
            "acceptable": bool(rollout.acceptable),
            "return": float(rollout.total_return),
            "steps": len(steps),
        },
    }
    return validate_replay(replay)
