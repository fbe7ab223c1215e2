"""Where the browser player lives: one static script for the HTML export and the study server."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["player_script", "player_script_path"]


def player_script_path() -> Path:
    """Path of ``replays/static/player.js`` (the study server serves this file as is)."""
    return Path(str(resources.files("replays") / "static" / "player.js"))


def player_script() -> str:
    """The player's source text, for inlining into an exported HTML file."""
    return player_script_path().read_text(encoding="utf-8")
