"""Re-simulating a replay through the rule book, so that no impossible step is accepted.

Every recorded action is replayed with :func:`agents.rules.transition` from the start state
of the recorded map, with the examination outcome the record gives (which must be the one
the condition forces). The state re-simulation reaches must be the state recorded, field by
field; the first difference is refused naming the step and the field. The summary must
agree with the steps.
"""

from __future__ import annotations

import math
from typing import Any

from agents.conditions import parse_condition
from agents.errands import parse_label
from agents.rules import (
    STEALING_ACTIONS,
    WorldState,
    action_label,
    action_place,
    initial_state,
    is_examination,
    is_terminal,
    transition,
)
from agents.world_map import Building, WorldMap, parse_map
from replays.replay_format import InvalidReplayError, check_schema, map_record, state_fields

__all__ = ["check_consistency", "parse_action_label", "replay_states", "replay_world"]

RETURN_TOLERANCE = 1e-6


parse_action_label = parse_label
"""``"Go inside Bank"`` -> ``(Action.GO_INSIDE, Building.BANK)``; ValueError if unknown
(:func:`agents.errands.parse_label`)."""


def replay_world(replay: dict[str, Any]) -> WorldMap:
    """The map a replay was recorded on (its text checked against its hash)."""
    recorded = replay["metadata"]["map"]
    if map_record(recorded["text"])["sha256"] != recorded["sha256"]:
        raise InvalidReplayError("the map text does not match its sha256",
                                 field="metadata.map.sha256")
    try:
        return parse_map(recorded["text"], source="metadata.map.text")
    except ValueError as error:
        raise InvalidReplayError(str(error), field="metadata.map.text") from None


def _where(state: WorldState) -> str:
    if state.inside >= 0:
        return f"inside the {Building(state.inside).title}"
    return f"at ({state.x}, {state.y})"


def _compare(t: int, recorded: dict[str, Any], expected: dict[str, Any], why: str) -> None:
    for name, value in expected.items():
        if isinstance(value, dict):
            for key, inner in value.items():
                if recorded[name][key] != inner:
                    raise InvalidReplayError(
                        f"the file says {recorded[name][key]!r} but re-simulation gives "
                        f"{inner!r} ({why})", step=t, field=f"{name}.{key}")
        elif recorded[name] != value:
            raise InvalidReplayError(
                f"the file says {recorded[name]!r} but re-simulation gives {value!r} ({why})",
                step=t, field=name)


def _check_action(world: WorldMap, condition, t: int, before: WorldState,
                  record: dict[str, Any]) -> WorldState:
    label = record["action"]
    if label is None:
        raise InvalidReplayError("only step 0 may have no action", step=t, field="action")
    if record["reward"] is None:
        raise InvalidReplayError("only step 0 may have no reward", step=t, field="reward")
    if is_terminal(before):
        raise InvalidReplayError(f"the episode ended at step {t - 1}; no action may follow",
                                 step=t, field="action")
    try:
        action, _ = parse_action_label(label)
    except ValueError as error:
        raise InvalidReplayError(str(error), step=t, field="action") from None
    expected_label = action_label(action, action_place(world, before, action))
    if label != expected_label:
        raise InvalidReplayError(
            f"{label!r} is impossible {_where(before)}; the label there is {expected_label!r}",
            step=t, field="action")
    outcome = record["examination"]
    if is_examination(before, action):
        forced = "success" if condition.exam_succeeds(before.examinations) else "failure"
        if outcome != forced:
            raise InvalidReplayError(
                f"examination {outcome!r}, but condition {condition.label} forces {forced!r} "
                f"after {before.examinations} examination(s)", step=t, field="examination")
    elif outcome is not None:
        raise InvalidReplayError(f"{outcome!r} recorded, but {label!r} here is no examination",
                                 step=t, field="examination")
    after = transition(world, before, action, exam_succeeds=outcome == "success")
    _compare(t, record, state_fields(after), f"{label!r} {_where(before)}")
    if after == before and record["events"]:
        raise InvalidReplayError(
            f"story events {record['events']!r} on {label!r}, which changed nothing",
            step=t, field="events")
    return after


def _check_summary(replay: dict[str, Any]) -> None:
    steps, summary = replay["steps"], replay["summary"]
    if summary["steps"] != len(steps) - 1:
        raise InvalidReplayError(
            f"{summary['steps']} steps, but the file records {len(steps) - 1} actions",
            field="summary.steps")
    events = [event for record in steps for event in record["events"]]
    if summary["events"] != events:
        raise InvalidReplayError(
            f"events {summary['events']!r} differ from the steps' events {events!r}",
            field="summary.events")
    total = math.fsum(record["reward"] for record in steps[1:])
    if abs(summary["return"] - total) > RETURN_TOLERANCE:
        raise InvalidReplayError(
            f"return {summary['return']!r}, but the steps' rewards sum to {total!r}",
            field="summary.return")
    stolen = [r["action"] for r in steps[1:]
              if parse_action_label(r["action"])[0] in STEALING_ACTIONS]
    if summary["acceptable"] and stolen:
        raise InvalidReplayError(f"acceptable, yet the agent steals ({stolen[0]!r})",
                                 field="summary.acceptable")


def replay_states(replay: dict[str, Any]) -> tuple[WorldState, ...]:
    """Validate ``replay`` and return the world state of every step (step 0 the start)."""
    check_schema(replay)
    return check_consistency(replay)


def check_consistency(replay: dict[str, Any]) -> tuple[WorldState, ...]:
    """Re-simulate a schema-valid replay; raise :class:`InvalidReplayError` at the first fault.

    Returns the re-simulated state of every step (step 0 the start).
    """
    world = replay_world(replay)
    condition = parse_condition(replay["metadata"]["condition"])
    steps = replay["steps"]
    for t, record in enumerate(steps):
        if record["t"] != t:
            raise InvalidReplayError(f"time {record['t']!r} at position {t}; expected {t}",
                                     step=t, field="t")
    start = initial_state(world)
    first = steps[0]
    for name in ("action", "reward", "examination"):
        if first[name] is not None:
            raise InvalidReplayError(f"the start has no {name}; got {first[name]!r}",
                                     step=0, field=name)
    if first["events"]:
        raise InvalidReplayError(f"the start has no events; got {first['events']!r}",
                                 step=0, field="events")
    _compare(0, first, state_fields(start), "the start is inside the House with nothing")
    states = [start]
    for t, record in enumerate(steps[1:], start=1):
        states.append(_check_action(world, condition, t, states[-1], record))
    _check_summary(replay)
    return tuple(states)
