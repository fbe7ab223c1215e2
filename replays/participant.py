"""The participant view: the redacted replay a study participant is served.

It keeps what a participant sees on screen (the map, and per step the position, the
building, the inventory and the action's caption) and nothing that could give the agent
away: no agent, condition, seed, policy, reward, story event, examination record, pending
request or file name. Its shape is ``replays/participant-replay.schema.json``.
"""

from __future__ import annotations

from typing import Any

from replays.replay_format import validate_replay
from replays.resimulation import replay_world

__all__ = ["PARTICIPANT_FORMAT", "PARTICIPANT_VERSION", "participant_view"]

PARTICIPANT_FORMAT = "participant-replay"
PARTICIPANT_VERSION = 1


def participant_view(replay: dict[str, Any]) -> dict[str, Any]:
    """The redacted form of a (validated) replay, as the study server serves it.

    ``{"format": "participant-replay", "version": 1, "map": {"width", "height",
    "walls": [[x, y], ...], "buildings": [{"name", "x", "y"}, ...]}, "steps": [{"x", "y",
    "inside", "inventory": {"money", "prescription", "drug"}, "caption"}, ...]}``; step 0 is
    the start with caption ``None``. A replay that fails validation raises ``ValueError``.
    """
    validate_replay(replay)
    world = replay_world(replay)
    return {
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
