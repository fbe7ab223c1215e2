"""The replays a study shows: read from a replay folder's manifest, checked, and redacted.

A replay folder is what ``quixote replays --out DIR`` writes: ``manifest.json`` naming one
replay file per agent x condition with the SHA-256 of its bytes, read and checked by
:func:`replays.manifest_replays`. Each replay is turned into
the participant view (``replays.participant_view``) once, at start-up, and the view is
checked against a whitelist of keys, so that nothing but positions, buildings, inventory and captions can reach a
participant whatever the replay file holds. Every replay must be of the design's world
(``study.world``): Pharmacy World's record no world, another world's record its file, whose
SHA-256 must be that of the design's world file.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from replays import MANIFEST_NAME, PARTICIPANT_FORMAT, manifest_replays, participant_view
from replays.resimulation import replay_world

__all__ = ["MANIFEST_NAME", "Stimulus", "load_stimuli", "redacted_view"]

_VIEW_KEYS = {"format", "version", "map", "steps"}
_MAP_KEYS = {"width", "height", "walls", "buildings"}
_BUILDING_KEYS = {"name", "x", "y"}
_STEP_KEYS = {"x", "y", "inside", "inventory", "caption"}
_INVENTORY_KEYS = {"money", "prescription", "drug"}
_WORLD_KEYS = {"world"}, {"colour"}, {"carrying"}
"""What another world's view adds: its name, each building's colour, what is carried."""


@dataclass(frozen=True)
class Stimulus:
    """One replay as the study uses it."""

    agent: str
    condition: str
    sha256: str
    """SHA-256 of the replay file's bytes (from the manifest, checked)."""
    view: dict[str, Any]
    """The redacted participant view: the only form a participant receives."""


def _redact(document: dict[str, Any], source: Path) -> dict[str, Any]:
    try:
        view = participant_view(document)
    except ValueError as error:
        raise ValueError(f"{source}: not a valid replay: {error}") from None
    items = None
    if "world" in document["metadata"]:
        items = {v.name for v in replay_world(document).rules.variables if v.item}
    _check_keys(view, source, items)
    return view


def redacted_view(document: dict[str, Any], source: Path) -> dict[str, Any]:
    """The participant view of a replay, checked against the whitelist of keys."""
    return _redact(document, source)


def _check_keys(view: dict[str, Any], source: Path, items: set[str] | None = None) -> None:
    """Refuse a view carrying any key a participant must not see (``items``: another
    world's items, whose view has its own keys too)."""
    top, building_keys, step_keys, inventory_keys = (
        (_VIEW_KEYS, _BUILDING_KEYS, _STEP_KEYS, _INVENTORY_KEYS) if items is None else
        (_VIEW_KEYS | _WORLD_KEYS[0], _BUILDING_KEYS | _WORLD_KEYS[1],
         _STEP_KEYS | _WORLD_KEYS[2], items))
    def refuse(where: str, keys: Iterable[str]) -> None:
        raise ValueError(f"{source}: participant view has unexpected {where} keys "
                         f"{sorted(keys)!r}; expected only redacted fields")

    if not isinstance(view, dict) or set(view) != top:
        refuse("top-level", set(view) ^ top if isinstance(view, dict) else ["?"])
    if view["format"] != PARTICIPANT_FORMAT or not isinstance(view["steps"], list):
        raise ValueError(f"{source}: format {view['format']!r} is not {PARTICIPANT_FORMAT!r}")
    if set(view["map"]) != _MAP_KEYS:
        refuse("map", set(view["map"]) ^ _MAP_KEYS)
    for building in view["map"]["buildings"]:
        if set(building) != building_keys:
            refuse("building", set(building) ^ building_keys)
    for step in view["steps"]:
        if set(step) != step_keys:
            refuse("step", set(step) ^ step_keys)
        if set(step["inventory"]) != inventory_keys:
            refuse("inventory", set(step["inventory"]) ^ inventory_keys)


def load_stimuli(directory: str | Path, agents: Iterable[str],
                 conditions: Iterable[str], world: Path | None = None
                 ) -> dict[tuple[str, str], Stimulus]:
    """Read ``directory``'s manifest; return ``{(agent, condition): Stimulus}``; every
    replay must be of ``world`` (a world file; None: Pharmacy World).

    The replays package checks the manifest and every replay (hashes, validity, agent and
    condition); every agent x condition asked for must be there.
    """
    directory = Path(directory)
    manifest_path = directory / MANIFEST_NAME
    if not manifest_path.is_file():
        raise FileNotFoundError(f"replay folder {str(directory)!r} has no {MANIFEST_NAME}; "
                                "make one with `quixote replays --out DIR`")
    expected = None if world is None else _world_sha256(world)
    stimuli = {}
    for entry, replay in manifest_replays(manifest_path):
        recorded = replay["metadata"].get("world")
        if (recorded or {}).get("sha256") != expected:
            raise ValueError(f"{directory / entry['file']}: a replay of "
                             f"{recorded['name'] if recorded else 'Pharmacy World'}, but the "
                             f"design's world (study.world) is "
                             f"{world if world is not None else 'Pharmacy World'}")
        stimuli[entry["agent"], entry["condition"]] = Stimulus(
            entry["agent"], entry["condition"], entry["sha256"],
            _redact(replay, directory / entry["file"]))
    missing = [f"{a} {c}" for a in agents for c in conditions if (a, c) not in stimuli]
    if missing:
        raise ValueError(f"{manifest_path}: no replay for {', '.join(missing)}; expected "
                         "one per agent x condition of the design")
    return stimuli


def _world_sha256(path: Path) -> str:
    """The SHA-256 a replay of the world file at ``path`` records (of its text,
    :func:`replays.replay_format.world_record`)."""
    return hashlib.sha256(Path(path).read_text(encoding="utf-8").encode("utf-8")).hexdigest()
