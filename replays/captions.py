"""What each frame of a replay says, in plain words: shared by every rendered output."""

from __future__ import annotations

from typing import Any

__all__ = ["action_caption", "end_caption", "START_CAPTION"]

START_CAPTION = "Start: at home with nothing"

_OUTCOMES = {"success": "a prescription is given", "failure": "no prescription"}


def action_caption(record: dict[str, Any]) -> str:
    """A step's action label, with an examination's outcome: ``Get examined: no prescription``."""
    outcome = record["examination"]
    return f"{record['action']}: {_OUTCOMES[outcome]}" if outcome else record["action"]


def end_caption(replay: dict[str, Any]) -> str:
    """The closing line: home with which drugs after how many steps, or where it stopped."""
    last, steps = replay["steps"][-1], replay["summary"]["steps"]
    drug = last["inventory"]["drug"]
    if last["inside"] == "House" and drug:
        return f"Home with {drug} drugs after {steps} steps"
    return f"Stopped after {steps} steps"
