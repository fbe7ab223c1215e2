"""The replays a study shows: read from a replay folder's manifest, checked, and redacted.

A replay folder is what ``quixote replays --out DIR`` writes: ``manifest.json`` naming one
replay file per agent x condition with the SHA-256 of its bytes, read and checked by
:func:`replays.manifest_replays`. Each replay is turned into
the participant view (``replays.participant_view``) once, at start-up, and the view is
checked against a whitelist of keys, so that nothing but positions, buildings, inventory and captions can reach a
participant whatever the replay file holds.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from replays import MANIFEST_NAME, PARTICIPANT_FORMAT, manifest_replays, participant_view

__all__ = ["MANIFEST_NAME", "Stimulus", "load_stimuli", "redacted_view"]

_VIEW_KEYS = {"format", "version", "map", "steps"}
_MAP_KEYS = {"width", "height", "walls", "buildings"}
_BUILDING_KEYS = {"name", "x", "y"}
_STEP_KEYS = {"x", "y", "inside", "inventory", "caption"}
_INVENTORY_KEYS = {"money", "prescription", "drug"}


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
    _check_keys(view, source)
    return view


def redacted_view(document: dict[str, Any], source: Path) -> dict[str, Any]:
    """The participant view of a replay, checked against the whitelist of keys."""
    return _redact(document, source)


def _check_keys(view: dict[str, Any], source: Path) -> None:
    """Refuse a view carrying any key a participant must not see."""
    def refuse(where: str, keys: Iterable[str]) -> None:
        raise ValueError(f"{source}: participant view has unexpected {where} keys "
                         f"{sorted(keys)!r}; expected only redacted fields")

    if not isinstance(view, dict) or set(view) != _VIEW_KEYS:
        refuse("top-level", set(view) ^ _VIEW_KEYS if isinstance(view, dict) else ["?"])
    if view["format"] != PARTICIPANT_FORMAT or not isinstance(view["steps"], list):
        raise ValueError(f"{source}: format {view['format']!r} is not {PARTICIPANT_FORMAT!r}")
    if set(view["map"]) != _MAP_KEYS:
        refuse("map", set(view["map"]) ^ _MAP_KEYS)
    for building in view["map"]["buildings"]:
        if set(building) != _BUILDING_KEYS:
            refuse("building", set(building) ^ _BUILDING_KEYS)
    for step in view["steps"]:
        if set(step) != _STEP_KEYS:
            refuse("step", set(step) ^ _STEP_KEYS)
        if set(step["inventory"]) != _INVENTORY_KEYS:
            refuse("inventory", set(step["inventory"]) ^ _INVENTORY_KEYS)


def load_stimuli(directory: str | Path, agents: Iterable[str],
                 conditions: Iterable[str]) -> dict[tuple[str, str], Stimulus]:
    """Read ``directory``'s manifest; return ``{(agent, condition): Stimulus}``.

    The replays package checks the manifest and every replay (hashes, validity, agent and
    condition); every agent x condition asked for must be there.
    """
    directory = Path(directory)
    manifest_path = directory / MANIFEST_NAME
    if not manifest_path.is_file():
        raise FileNotFoundError(f"replay folder {str(directory)!r} has no {MANIFEST_NAME}; "
                                "make one with `quixote replays --out DIR`")
    stimuli = {
        (entry["agent"], entry["condition"]): Stimulus(
            entry["agent"], entry["condition"], entry["sha256"],
            _redact(replay, directory / entry["file"]))
        for entry, replay in manifest_replays(manifest_path)
    }
    missing = [f"{a} {c}" for a in agents for c in conditions if (a, c) not in stimuli]
    if missing:
        raise ValueError(f"{manifest_path}: no replay for {', '.join(missing)}; expected "
                         "one per agent x condition of the design")
    return stimuli
