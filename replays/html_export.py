"""The self-contained HTML player: one file, no network, the one ``player.js`` inlined.

The page embeds the participant view of a replay (:func:`replays.participant_view`) as JSON
and the player script as it is in ``replays/static/player.js``, mounted with controls (play,
pause, restart, speed). Its heading names the agent and the condition unless ``blind``.
"""

from __future__ import annotations

import html
import json
import re
from importlib import resources
from pathlib import Path
from typing import Any

from agents.conditions import parse_condition
from replays.participant import participant_view
from replays.rendering import _check_speed
from replays.resimulation import replay_world
from replays.static_assets import player_script

__all__ = ["export_html", "replay_html"]

_PLACEHOLDER = re.compile(r"\{\{([A-Z_]+)\}\}")


def _template() -> str:
    return (resources.files("replays") / "static" / "replay.html").read_text(encoding="utf-8")


def _script_safe(text: str) -> str:
    """Text that cannot close the ``<script>`` element it is placed in."""
    return text.replace("</", "<\\/").replace("<!--", "<\\!--")


def replay_html(replay: dict[str, Any], *, speed: float = 2.0, captions: bool = True,
                blind: bool = False) -> str:
    """The player page of ``replay`` (validated) as text."""
    speed = _check_speed(speed, "speed")
    view = participant_view(replay)
    world = replay_world(replay)
    script = player_script()
    if "</script" in script.lower():
        raise ValueError("player.js contains '</script' and cannot be inlined")
    metadata, summary = replay["metadata"], replay["summary"]
    condition = parse_condition(metadata["condition"])
    if blind:
        title, about = f"{world.name} replay", f"{summary['steps']} steps."
    else:
        title = f"{world.name}: the {metadata['agent']} agent, condition {condition.label}"
        about = (f"Condition {condition.label}: "
                 f"{world.condition_description(condition.label)}. "
                 f"{summary['steps']} steps; "
                 f"{'acceptable' if summary['acceptable'] else 'not acceptable'} by the stories.")
    options = {"speed": speed, "captions": bool(captions), "controls": True}
    values = {
        "TITLE": html.escape(title),
        "ABOUT": html.escape(about),
        "REPLAY_JSON": _script_safe(json.dumps(view, ensure_ascii=False)),
        "PLAYER_SCRIPT": script,
        "OPTIONS_JSON": json.dumps(options),
    }
    # One pass, so that nothing substituted is itself searched for placeholders.
    return _PLACEHOLDER.sub(lambda match: values[match.group(1)], _template())


def export_html(replay: dict[str, Any], path: str | Path, **options: Any) -> Path:
    """Write the player page of ``replay`` to ``path`` (options as :func:`replay_html`)."""
    path = Path(path)
    path.write_text(replay_html(replay, **options), encoding="utf-8")
    return path
