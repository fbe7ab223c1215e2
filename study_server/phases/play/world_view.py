"""What a player is shown of the design's world, and how a play's world state is stored.

Everything here is read from the world (:class:`agents.world.World`, the design's world
file): the map in the replay player's form with each place's colour, the controls (each
move with its label and its step on the grid, the labels of going inside and going
outside), the state with what is carried and the actions available, and the caption of a
step. Nothing names a place or an item of any world.
"""

from __future__ import annotations

from functools import cache
from typing import Any

from agents.world import FAILURE, SUCCESS, World
from agents.world_drawing import PALETTE
from agents.world_rules import OUTCOMES

__all__ = [
    "action_numbers",
    "controls_view",
    "decode_state",
    "encode_state",
    "map_view",
    "outcome_slot",
    "play_caption",
    "state_view",
]


def encode_state(state) -> str:
    """A world state as stored: its fields as integers, comma-joined."""
    return ",".join(str(int(value)) for value in state)


def decode_state(world: World, text: str):
    """The inverse of :func:`encode_state`, a state of ``world``."""
    values = [int(value) for value in text.split(",")]
    fields = world.state_type._fields
    if len(values) != len(fields):
        raise ValueError(f"stored state {text!r} has {len(values)} fields; {world.name}'s "
                         f"state has {len(fields)} ({', '.join(fields)})")
    decoded: list[Any] = values[:3]
    for name, value in zip(fields[3:], values[3:], strict=True):
        values_of = world.value_types.get(name)
        decoded.append(bool(value) if values_of is None else values_of(value))
    return world.state_type._make(decoded)


@cache
def map_view(world: World) -> dict[str, Any]:
    """The map in the participant replay's form, each place with its ``colour`` (the world
    file's, else the drawings' palette by number); made once a world, read only."""
    return {"width": world.width, "height": world.height,
            "walls": [[x, y] for x, y in sorted(world.walls)],
            "buildings": [{"name": place.name, "x": world.buildings[number][0],
                           "y": world.buildings[number][1],
                           "colour": place.colour or PALETTE[number % len(PALETTE)]}
                          for number, place in enumerate(world.rules.places)]}


@cache
def action_numbers(world: World) -> dict[str, int]:
    """The labels a client may send (the world's, without a place) -> action numbers; made
    once a world, read only."""
    return {world.action_label(a): a for a in range(world.n_actions)}


@cache
def controls_view(world: World) -> dict[str, Any]:
    """The controls a page draws (made once a world, read only): every move (its label and
    ``[dx, dy]``, y growing
    southwards) and the bare labels of going inside and going outside."""
    rules = world.rules.actions
    enter = next((a.label for a in rules if a.kind == "enter"), None)
    leave = next((a.label for a in rules if a.kind == "exit"), None)
    return {"moves": [{"label": rules[a].label, "step": list(world.move_steps[a])}
                      for a in world.move_actions],
            "enter": enter, "exit": leave}


def state_view(world: World, state) -> dict[str, Any]:
    """Where the player is, what they carry (each item by its value, and in words), and
    the labels of the actions they may send here."""
    place = world.place_of(state)
    inventory = {}
    for variable in world.rules.variables:
        if variable.item:
            value = world.value_name(state, variable.name)
            inventory[variable.name] = None if value == "none" else value
    return {"x": int(state.x), "y": int(state.y),
            "inside": None if place is None else world.place_names[place],
            "inventory": inventory, "carrying": world.inventory_text(state),
            "available": [world.action_label(a) for a in world.actions_at(place)]}


def outcome_slot(world: World, condition: str, state, action: int) -> tuple[int, str | None]:
    """The outcome ``condition`` fixes for ``action`` in ``state``: its slot and name
    (``success``/``failure``), or (:data:`SUCCESS`, None) when nothing is uncertain here."""
    if not world.is_uncertain(state, action):
        return SUCCESS, None
    slot = world.forced_outcome(condition, state, action)
    return slot, OUTCOMES[slot]


def play_caption(world: World, label: str, changed: bool, outcome: str | None,
                 after) -> str:
    """What happened, for the player: ``Order food: the dish is sold out`` (an uncertain
    outcome as the world file calls it), ``Pay the bill: nothing happens``, ``Go inside Home:
    the errand is done, carrying wallet``, or the label."""
    if outcome is not None:
        action, _ = world.parse_label(label)
        rule = world.rules.actions[action]
        slot = FAILURE if outcome == "failure" else SUCCESS
        called = rule.outcomes[slot].called or (
            f"{rule.label.lower()} {'fails' if slot == FAILURE else 'succeeds'}")
        return f"{label}: {called}"
    if not changed:
        return f"{label}: nothing happens"
    if world.is_terminal(after):
        return f"{label}: the errand is done, carrying {world.inventory_text(after)}"
    return label
