"""What each frame of a replay says, in plain words: shared by every rendered output."""

from __future__ import annotations

from typing import Any

__all__ = ["action_caption", "end_caption", "start_caption", "START_CAPTION"]

START_CAPTION = "Start: at home with nothing"
"""Pharmacy World's start caption."""

_OUTCOMES = {"success": "a prescription is given", "failure": "no prescription"}


def start_caption(replay: dict[str, Any], world=None) -> str:
    """The opening line: ``Start: at home with nothing`` (another world: its start place)."""
    if world is None or "world" not in replay["metadata"]:
        return START_CAPTION
    return f"Start: in the {world.rules.start} with nothing"


def action_caption(record: dict[str, Any], world=None) -> str:
    """A step's action label, with an examination's outcome: ``Get examined: no prescription``
    (another world, ``world``: the outcome's first words in its world file)."""
    outcome = record["examination"]
    if not outcome:
        return record["action"]
    if world is None:
        return f"{record['action']}: {_OUTCOMES[outcome]}"
    number, _ = world.parse_label(record["action"])
    rule = world.rules.actions[number]
    said = next((o.words[0] for o in rule.outcomes or () if o.name == outcome and o.words),
                outcome)
    return f"{record['action']}: {said}"


def end_caption(replay: dict[str, Any], world=None) -> str:
    """The closing line: home with which drugs after how many steps, or where it stopped
    (another world, ``world``: whether it reached its goal)."""
    last, steps = replay["steps"][-1], replay["summary"]["steps"]
    if world is not None and "world" in replay["metadata"]:
        if last["inside"] == world.rules.goal.at and _holds(world, last):
            return f"Goal reached after {steps} steps"
        return f"Stopped after {steps} steps"
    drug = last["inventory"]["drug"]
    if last["inside"] == "House" and drug:
        return f"Home with {drug} drugs after {steps} steps"
    return f"Stopped after {steps} steps"


def _holds(world, record: dict[str, Any]) -> bool:
    values = {**record["inventory"], **record.get("state", {})}
    return all((values[name] if values[name] is not None else "none") in allowed
               for name, allowed in world.rules.goal.holding)
