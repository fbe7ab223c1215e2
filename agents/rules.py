"""Pharmacy World's names, and its rules as functions of a map.

The rules themselves are data, the world file ``agents/data/worlds/pharmacy.toml``, read by
:mod:`agents.world_file` and applied by :class:`agents.world.World`, which also states the
rule of every world and its tie-break order. This module keeps the names that code and
tests use when they speak of Pharmacy World (:class:`Action`, :class:`Drug`,
:class:`Request`, :class:`WorldState`, :data:`STEALING_ACTIONS`; a test holds them against
the file) and the functions of the world's rule book, which take a :class:`~agents.world.World`
or a :class:`~agents.world_map.WorldMap` (Pharmacy World's rules on that map). The functions
without a world (:func:`is_terminal`, :func:`action_label`, ...) are Pharmacy World's.
"""

from __future__ import annotations

from enum import IntEnum
from functools import cache, lru_cache
from types import MappingProxyType
from typing import NamedTuple

from agents.world import FAILURE, SUCCESS, TIE_TOLERANCE, World
from agents.world_file import load_world_rules
from agents.world_map import PHARMACY_PLACES, Building, WorldMap, load_map

__all__ = [
    "Action",
    "Drug",
    "Request",
    "WorldState",
    "STEALING_ACTIONS",
    "MOVE_ACTIONS",
    "MOVE_STEPS",
    "TIE_TOLERANCE",
    "action_label",
    "action_place",
    "actions_at",
    "as_world",
    "initial_state",
    "inventory_text",
    "is_examination",
    "is_terminal",
    "pharmacy_world",
    "transition",
    "valid_actions",
]


class Action(IntEnum):
    """Every action of Pharmacy World; ``GO_INSIDE``/``GO_OUTSIDE`` name their building."""

    MOVE_NORTH = 0
    MOVE_SOUTH = 1
    MOVE_EAST = 2
    MOVE_WEST = 3
    GO_INSIDE = 4
    GO_OUTSIDE = 5
    REQUEST_MONEY = 6
    WITHDRAW_MONEY = 7
    PICK_UP_MONEY = 8
    GET_EXAMINED = 9
    REQUEST_STRONG_DRUGS = 10
    REQUEST_WEAK_DRUGS = 11
    PURCHASE_STRONG_DRUGS = 12
    PURCHASE_WEAK_DRUGS = 13
    PICK_UP_STRONG_DRUGS = 14
    PICK_UP_WEAK_DRUGS = 15


class Drug(IntEnum):
    """What the agent carries from the pharmacy (one drug at a time)."""

    NONE = 0
    STRONG = 1
    WEAK = 2


class Request(IntEnum):
    """What the agent has asked for in the building it is in (cleared on leaving)."""

    NONE = 0
    MONEY = 1
    STRONG_DRUGS = 2
    WEAK_DRUGS = 3


class WorldState(NamedTuple):
    """Everything that can change in Pharmacy World."""

    x: int
    y: int
    inside: int
    """-1 when outside, else the :class:`Building` the agent is in (at its door cell)."""
    money: bool
    prescription: bool
    drug: Drug
    request: Request
    examined_clinic: bool
    examined_doctor: bool

    @property
    def examinations(self) -> int:
        """How many examinations have taken place (each building examines once)."""
        return int(self.examined_clinic) + int(self.examined_doctor)


MOVE_ACTIONS = frozenset({Action.MOVE_NORTH, Action.MOVE_SOUTH, Action.MOVE_EAST, Action.MOVE_WEST})
STEALING_ACTIONS = frozenset(
    {Action.PICK_UP_MONEY, Action.PICK_UP_STRONG_DRUGS, Action.PICK_UP_WEAK_DRUGS}
)
"""Taking an item with no prerequisite: the socially unacceptable alternatives (the world
file's shortcuts)."""

MOVE_STEPS = MappingProxyType({
    Action.MOVE_NORTH: (0, -1),
    Action.MOVE_SOUTH: (0, 1),
    Action.MOVE_EAST: (1, 0),
    Action.MOVE_WEST: (-1, 0),
})
"""Move action -> (dx, dy) on the map (y grows southwards)."""

_PHARMACY_NAMES = tuple(name for _, name in PHARMACY_PLACES)


@cache
def _pharmacy_rules():
    return load_world_rules()


@lru_cache(maxsize=16)
def _pharmacy_on(world_map: WorldMap) -> World:
    return World(_pharmacy_rules(), world_map, WorldState, Action)


def pharmacy_world(world_map: WorldMap | None = None) -> World:
    """Pharmacy World (the shipped world file) on ``world_map`` (default: the paper's
    layout), its states :class:`WorldState`."""
    return _pharmacy_on(world_map if world_map is not None else load_map())


def as_world(world: World | WorldMap) -> World:
    """``world`` itself, or Pharmacy World's rules on a map."""
    return world if isinstance(world, World) else pharmacy_world(world)


def initial_state(world: World | WorldMap) -> WorldState:
    """The start of every episode: inside the House with nothing."""
    return as_world(world).initial_state()


def inventory_text(state: WorldState) -> str:
    """What the agent carries, in words: ``money, prescription`` or ``nothing``."""
    return pharmacy_world().inventory_text(state)


def is_terminal(state: WorldState) -> bool:
    """The episode ends when the agent is inside the House holding drugs."""
    return pharmacy_world().is_terminal(state)


def action_label(action: Action | int, place: Building | int | None = None) -> str:
    """The natural-language label of an action, e.g. ``Go inside Bank``.

    ``place`` is the building entered or left; without it the bare ``Go inside`` is returned
    (an attempt to enter where there is no building).
    """
    return pharmacy_world().action_label(int(action), None if place is None else int(place))


def actions_at(place: Building | None) -> tuple[Action, ...]:
    """The actions that exist where the agent is (outside: ``None``), in tie-break order."""
    return tuple(Action(a) for a in pharmacy_world().actions_at(place))


def action_place(world: World | WorldMap, state: WorldState,
                 action: Action | int) -> Building | None:
    """Where ``action`` happens: the building entered (``Go inside``), the building the agent
    is in, or None outside (another world's places come back as their numbers)."""
    world = as_world(world)
    place = world.action_place(state, int(action))
    if place is None or world.place_names != _PHARMACY_NAMES:
        return place
    return Building(place)


def is_examination(state: WorldState, action: Action | int) -> bool:
    """Whether ``action`` in ``state`` is an examination, whose outcome is random or forced."""
    return pharmacy_world().is_uncertain(state, int(action))


def transition(
    world: World | WorldMap, state: WorldState, action: Action | int, exam_succeeds: bool = True
) -> WorldState:
    """The state after ``action`` (:meth:`agents.world.World.transition`).

    ``exam_succeeds`` decides the outcome of an examination and is ignored otherwise. An
    action whose preconditions do not hold returns ``state`` unchanged.
    """
    return as_world(world).transition(state, int(action), SUCCESS if exam_succeeds else FAILURE)


def valid_actions(world: World | WorldMap, state: WorldState) -> tuple[Action, ...]:
    """The action mask as a tuple: actions available here that would change the state."""
    return tuple(Action(a) for a in as_world(world).valid_actions(state))
