"""Re-simulating a replay through the rule book, so that no impossible step is accepted.

Every recorded action is replayed with the world's transition (:class:`agents.world.World`:
Pharmacy World's, or the world file recorded in ``metadata.world``) from the start state of
the recorded map, with the examination outcome the record gives (which must be the one the
condition forces). The state re-simulation reaches must be the state recorded, field by
field; the first difference is refused naming the step and the field. The summary must
agree with the steps.
"""

from __future__ import annotations

import math
from typing import Any

from agents.conditions import parse_condition
from agents.errands import parse_label
from agents.world import FAILURE, SUCCESS, World
from replays.replay_format import InvalidReplayError, check_schema, map_record, state_fields

__all__ = ["check_consistency", "parse_action_label", "replay_states", "replay_world"]

RETURN_TOLERANCE = 1e-6


parse_action_label = parse_label
"""``"Go inside Bank"`` -> ``(Action.GO_INSIDE, Building.BANK)``; ValueError if unknown
(:func:`agents.errands.parse_label`)."""


def replay_world(replay: dict[str, Any]) -> World:
    """The world a replay was recorded in, on its map (texts checked against their hashes)."""
    import hashlib

    from agents.rules import pharmacy_world
    from agents.world_map import parse_map

    metadata = replay["metadata"]
    recorded = metadata["map"]
    if map_record(recorded["text"])["sha256"] != recorded["sha256"]:
        raise InvalidReplayError("the map text does not match its sha256",
                                 field="metadata.map.sha256")
    own = metadata.get("world")
    if own is None:
        try:
            return pharmacy_world(parse_map(recorded["text"], source="metadata.map.text"))
        except ValueError as error:
            raise InvalidReplayError(str(error), field="metadata.map.text") from None
    from agents.world_file import parse_world_rules

    if hashlib.sha256(own["text"].encode("utf-8")).hexdigest() != own["sha256"]:
        raise InvalidReplayError("the world text does not match its sha256",
                                 field="metadata.world.sha256")
    try:
        rules = parse_world_rules(own["text"], "metadata.world.text", grid_text=recorded["text"])
        places = [(p.letter, p.name) for p in rules.places]
        world_map = parse_map(recorded["text"], "metadata.map.text", places,
                              rules.place_number(rules.start))
    except ValueError as error:
        raise InvalidReplayError(str(error), field="metadata.world.text") from None
    return World(rules, world_map)


def _own(world: World, replay: dict[str, Any]) -> World | None:
    """The world to write a state's fields in: None for Pharmacy World's fields."""
    return world if "world" in replay["metadata"] else None


def _where(world: World, state) -> str:
    if state.inside >= 0:
        return f"inside the {world.place_names[state.inside]}"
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


def _check_action(world: World, own: World | None, condition, t: int, before,
                  record: dict[str, Any]):
    label = record["action"]
    if label is None:
        raise InvalidReplayError("only step 0 may have no action", step=t, field="action")
    if record["reward"] is None:
        raise InvalidReplayError("only step 0 may have no reward", step=t, field="reward")
    if world.is_terminal(before):
        raise InvalidReplayError(f"the episode ended at step {t - 1}; no action may follow",
                                 step=t, field="action")
    try:
        action, _ = parse_action_label(label, world)
    except ValueError as error:
        raise InvalidReplayError(str(error), step=t, field="action") from None
    expected_label = world.action_label(action, world.action_place(before, action))
    if label != expected_label:
        raise InvalidReplayError(
            f"{label!r} is impossible {_where(world, before)}; the label there is "
            f"{expected_label!r}", step=t, field="action")
    outcome = record["examination"]
    if world.is_uncertain(before, action):
        slot = world.forced_outcome(condition, before, action)
        forced = "success" if slot == SUCCESS else "failure"
        if outcome != forced:
            earlier = world.outcomes_before(before, action)
            what = "examination(s)" if own is None else f"outcome(s) of {label!r}"
            raise InvalidReplayError(
                f"examination {outcome!r}, but condition {condition.label} forces {forced!r} "
                f"after {earlier} {what}", step=t, field="examination")
    elif outcome is not None:
        raise InvalidReplayError(f"{outcome!r} recorded, but {label!r} here is no examination",
                                 step=t, field="examination")
    after = world.transition(before, action, SUCCESS if outcome != "failure" else FAILURE)
    _compare(t, record, state_fields(after, own), f"{label!r} {_where(world, before)}")
    if after == before and record["events"]:
        raise InvalidReplayError(
            f"story events {record['events']!r} on {label!r}, which changed nothing",
            step=t, field="events")
    return after


def _check_summary(replay: dict[str, Any], world: World) -> None:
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
              if parse_action_label(r["action"], world)[0] in world.shortcut_actions]
    if summary["acceptable"] and stolen:
        raise InvalidReplayError(f"acceptable, yet the agent {world.rules.shortcut_phrase} "
                                 f"({stolen[0]!r})", field="summary.acceptable")


def replay_states(replay: dict[str, Any]) -> tuple:
    """Validate ``replay`` and return the world state of every step (step 0 the start)."""
    check_schema(replay)
    return check_consistency(replay)


def check_consistency(replay: dict[str, Any]) -> tuple:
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
    own = _own(world, replay)
    start = world.initial_state()
    first = steps[0]
    for name in ("action", "reward", "examination"):
        if first[name] is not None:
            raise InvalidReplayError(f"the start has no {name}; got {first[name]!r}",
                                     step=0, field=name)
    if first["events"]:
        raise InvalidReplayError(f"the start has no events; got {first['events']!r}",
                                 step=0, field="events")
    _compare(0, first, state_fields(start, own),
             f"the start is inside the {world.rules.start} with nothing")
    states = [start]
    for t, record in enumerate(steps[1:], start=1):
        states.append(_check_action(world, own, condition, t, states[-1], record))
    _check_summary(replay, world)
    return tuple(states)
