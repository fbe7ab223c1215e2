"""The replay file format (version 1): building records, writing, loading and validating.

A replay is a JSON object described by ``replays/replay.schema.json``: ``metadata`` (agent,
condition, seed, map, policy hash, package version, creation time), ``steps`` (one record per
time step; step 0 is the start, before any action; step ``t`` holds the action taken at time
``t`` and the state after it) and ``summary`` (events, acceptable, return, steps).

Loading validates in three layers, each refusal a :class:`InvalidReplayError` (a
``ValueError``) naming the step and the field: the format and version, the JSON Schema, then
a re-simulation of every step through :func:`agents.rules.transition`
(:mod:`replays.resimulation`), so a move through a wall or an item from nowhere is caught.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from agents.rules import Drug, Request, WorldState
from agents.world_map import Building

__all__ = [
    "REPLAY_FORMAT",
    "REPLAY_VERSION",
    "InvalidReplayError",
    "check_schema",
    "created_at_now",
    "is_shipped_world",
    "load_replay",
    "loads_replay",
    "map_record",
    "read_schema",
    "replay_bytes",
    "state_fields",
    "step_record",
    "validate_replay",
    "world_record",
    "write_replay",
]

REPLAY_FORMAT = "quixote-replay"
REPLAY_VERSION = 1

_DRUG_NAMES = {Drug.NONE: None, Drug.STRONG: "strong", Drug.WEAK: "weak"}
_REQUEST_NAMES = {Request.NONE: None, Request.MONEY: "money",
                  Request.STRONG_DRUGS: "strong drugs", Request.WEAK_DRUGS: "weak drugs"}


class InvalidReplayError(ValueError):
    """A replay that is refused; ``step`` (or None) and ``field`` say where."""

    def __init__(self, message: str, *, step: int | None = None, field: str = "") -> None:
        where = ", ".join(part for part in (
            f"step {step}" if step is not None else "", f"field {field!r}" if field else ""
        ) if part)
        super().__init__(f"{where}: {message}" if where else message)
        self.step = step
        self.field = field


@cache
def _schema_text(name: str) -> str:
    return (resources.files("replays") / name).read_text(encoding="utf-8")


def read_schema(name: str = "replay.schema.json") -> dict[str, Any]:
    """A JSON Schema shipped in ``replays/`` (a fresh copy each call)."""
    return json.loads(_schema_text(name))


def state_fields(state: WorldState, world=None) -> dict[str, Any]:
    """The state as a step record writes it: position, building, inventory, request.

    In another world than the shipped Pharmacy World (``world``, a replay with
    ``metadata.world``) the inventory holds the world's items and ``state`` its other
    variables, each by its value's name.
    """
    if world is not None and not is_shipped_world(world):
        inventory, other = {}, {}
        for variable in world.rules.variables:
            value = world.value_name(state, variable.name)
            if variable.item:
                inventory[variable.name] = None if value == "none" else value
            else:
                other[variable.name] = value
        return {"x": int(state.x), "y": int(state.y),
                "inside": None if state.inside < 0 else world.place_names[state.inside],
                "inventory": inventory, "state": other}
    return {
        "x": int(state.x),
        "y": int(state.y),
        "inside": None if state.inside < 0 else Building(state.inside).title,
        "inventory": {
            "money": bool(state.money),
            "prescription": bool(state.prescription),
            "drug": _DRUG_NAMES[Drug(state.drug)],
        },
        "request": _REQUEST_NAMES[Request(state.request)],
    }


def step_record(t: int, state: WorldState, action: str | None = None,
                events: tuple[str, ...] | list[str] = (), reward: float | None = None,
                examination: str | None = None, world=None) -> dict[str, Any]:
    """One step's record: time ``t``, the state after the action, and the action's details
    (``world``: as :func:`state_fields`)."""
    return {"t": int(t), **state_fields(state, world), "action": action, "events": list(events),
            "reward": None if reward is None else float(reward), "examination": examination}


def is_shipped_world(world) -> bool:
    """Whether ``world`` (a :class:`~agents.world.World`, or a map) is the shipped Pharmacy
    World, whose replays record no ``metadata.world``."""
    from agents.world import World
    from agents.world_file import is_default_world

    return not isinstance(world, World) or is_default_world(world.rules.source)


def world_record(world) -> dict[str, str]:
    """The metadata's ``world``: the world file's name, text and SHA-256."""
    text = Path(world.rules.source).read_text(encoding="utf-8")
    return {"name": world.name, "text": text,
            "sha256": hashlib.sha256(text.encode("utf-8")).hexdigest()}


def map_record(map_text: str) -> dict[str, str]:
    """The metadata's ``map``: the map file's text and its SHA-256."""
    return {"text": map_text, "sha256": hashlib.sha256(map_text.encode("utf-8")).hexdigest()}


def created_at_now() -> str:
    """UTC now as ``YYYY-MM-DDTHH:MM:SSZ``, or ``SOURCE_DATE_EPOCH`` when that is set."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch is not None:
        try:
            seconds = int(epoch)
        except ValueError:
            raise ValueError(
                f"SOURCE_DATE_EPOCH={epoch!r} is not a whole number of seconds") from None
    else:
        seconds = int(time.time())
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(seconds))


def _path_text(path) -> str:
    return ".".join(str(part) for part in path)


def check_schema(replay: Any) -> None:
    """Check the format, the version and the JSON Schema (not yet the re-simulation)."""
    from jsonschema import Draft202012Validator

    if not isinstance(replay, dict):
        raise InvalidReplayError(
            f"a replay is a JSON object, got {type(replay).__name__}")
    if replay.get("format") != REPLAY_FORMAT:
        raise InvalidReplayError(
            f"format {replay.get('format')!r} is not a replay; expected {REPLAY_FORMAT!r}",
            field="format")
    if replay.get("version") != REPLAY_VERSION:
        raise InvalidReplayError(
            f"version {replay.get('version')!r} is not supported; expected {REPLAY_VERSION}",
            field="version")
    validator = Draft202012Validator(read_schema())
    errors = sorted(validator.iter_errors(replay), key=lambda e: list(map(str, e.absolute_path)))
    if not errors:
        return
    error = errors[0]
    path = list(error.absolute_path)
    if error.validator == "required":
        missing = next((name for name in error.validator_value if name not in error.instance),
                       "")
        path.append(missing)
    step = None
    if len(path) >= 2 and path[0] == "steps" and isinstance(path[1], int):
        step, path = path[1], path[2:]
    raise InvalidReplayError(error.message, step=step, field=_path_text(path) or "(top level)")


def validate_replay(replay: Any) -> dict[str, Any]:
    """Check ``replay`` fully (version, schema, re-simulation, summary); return it unchanged."""
    from replays.resimulation import check_consistency

    check_schema(replay)
    check_consistency(replay)
    return replay


def replay_bytes(replay: dict[str, Any]) -> bytes:
    """The exact bytes written for ``replay`` (stable, so files hash the same every run)."""
    return (json.dumps(replay, indent=1, ensure_ascii=False) + "\n").encode("utf-8")


def write_replay(replay: dict[str, Any], path: str | Path) -> Path:
    """Validate ``replay`` and write it to ``path``; return the path."""
    validate_replay(replay)
    path = Path(path)
    path.write_bytes(replay_bytes(replay))
    return path


def load_replay(path: str | Path) -> dict[str, Any]:
    """Read a replay file and validate it; refuse a bad one naming the step and the field."""
    path = Path(path)
    return loads_replay(path.read_text(encoding="utf-8"), path)


def loads_replay(text: str | bytes, source: str | Path = "<replay>") -> dict[str, Any]:
    """Parse a replay's JSON text (or its UTF-8 bytes) and validate it like :func:`load_replay`;
    ``source`` names it in the refusals."""
    if isinstance(text, bytes):
        text = text.decode("utf-8")
    try:
        replay = json.loads(text)
    except json.JSONDecodeError as error:
        raise InvalidReplayError(
            f"{source}: not JSON (line {error.lineno}, column {error.colno}: {error.msg})"
        ) from None
    try:
        return validate_replay(replay)
    except InvalidReplayError as error:
        located = InvalidReplayError(f"{source}: {error}")
        located.step, located.field = error.step, error.field
        raise located from None
