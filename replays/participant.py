"""The participant view: the redacted replay a study participant is served.

It keeps what a participant sees on screen (the map, and per step the position, the
building, the inventory and the action's caption) and nothing that could give the agent
away: no agent, condition, seed, policy, reward, story event, examination record, pending
request or file name. Its shape is ``replays/participant-replay.schema.json``.
"""

from __future__ import annotations

from typing import Any

from agents.world_drawing import PALETTE
from replays.replay_format import validate_replay
from replays.resimulation import replay_world

__all__ = ["PARTICIPANT_FORMAT", "PARTICIPANT_VERSION", "carrying_text", "participant_view"]

PARTICIPANT_FORMAT = "participant-replay"
PARTICIPANT_VERSION = 1


def participant_view(replay: dict[str, Any]) -> dict[str, Any]:
    """The redacted form of a (validated) replay, as the study server serves it.

    ``{"format": "participant-replay", "version": 1, "map": {"width", "height",
    "walls": [[x, y], ...], "buildings": [{"name", "x", "y"}, ...]}, "steps": [{"x", "y",
    "inside", "inventory": {"money", "prescription", "drug"}, "caption"}, ...]}``; step 0 is
    the start with caption ``None``. A replay that fails validation raises ``ValueError``.

    A replay of another world (its metadata records the world file) names the world
    (``"world": {"name"}``), gives each building its ``colour`` and each step the world's
    ``inventory`` (its items) and ``carrying``, the inventory in words as the world file
    shows it: a player needs no knowledge of the world's items.
    """
    validate_replay(replay)
    world = replay_world(replay)
    view = {
        "format": PARTICIPANT_FORMAT,
        "version": PARTICIPANT_VERSION,
        "map": {
            "width": world.width,
            "height": world.height,
            "walls": [[x, y] for x, y in sorted(world.walls)],
            "buildings": [
                {"name": name, "x": world.buildings[number][0],
                 "y": world.buildings[number][1]}
                for number, name in enumerate(world.place_names)
            ],
        },
        "steps": [
            {
                "x": record["x"],
                "y": record["y"],
                "inside": record["inside"],
                "inventory": dict(record["inventory"]),
                "caption": record["action"],
            }
            for record in replay["steps"]
        ],
    }
    if "world" in replay["metadata"]:  # another world: what the player cannot know
        view["world"] = {"name": world.name}
        for number, (building, place) in enumerate(zip(view["map"]["buildings"],
                                                       world.rules.places, strict=True)):
            building["colour"] = place.colour or PALETTE[number % len(PALETTE)]
        for step, record in zip(view["steps"], replay["steps"], strict=True):
            step["carrying"] = carrying_text(world, record["inventory"])
    return view


def carrying_text(world, inventory: dict[str, Any]) -> str:
    """A replay step's ``inventory`` (item -> true/false, or the kind held) in words, as the
    world file shows it (``wallet, food``), or ``nothing``."""
    held = []
    for variable in world.rules.variables:
        value = inventory.get(variable.name) if variable.item else None
        shown = variable.shown or variable.name.replace("_", " ")
        if value is True:
            held.append(shown)
        elif isinstance(value, str) and value != "none":
            held.append(shown.replace("{kind}", value))
    return ", ".join(held) or "nothing"
