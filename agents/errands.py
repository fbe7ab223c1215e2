"""Errand sequences: what a player or an agent did, leaving out how it walked.

An *errand* is a non-movement action that changed the world (``Go inside Bank``,
``Request money``, ``Get examined``, ...): an action whose preconditions did not hold (asking
to withdraw before asking the teller, a second examination in one building) changed nothing
and is no errand, and neither is a move. Two episodes with the same errand sequence did the
same things in the same order, whatever paths they walked between the buildings.

This module holds what the data-driven human agent and the believability measure share:

- :func:`errand_sequence` reads the errands off a list of action labels by re-simulating them
  with the world's transition (the uncertain outcomes forced by the condition);
- :func:`edit_distance` and :func:`normalised_edit_distance` compare two sequences;
- :func:`most_common_sequence` picks, per condition, what most players did;
- :func:`walk_errands` turns an errand sequence into actions, walking shortest paths;
- :class:`PlayedHumanPolicy` is the data-driven human agent (``human-played``): per
  condition, the most common errand sequence of real plays, walked by shortest paths.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from agents.conditions import Condition, parse_condition
from agents.human import _distances
from agents.rules import as_world, pharmacy_world
from agents.world import SUCCESS, World
from agents.world_map import PHARMACY_PLACES, Building, WorldMap

if TYPE_CHECKING:
    from agents.product import ProductMDP

__all__ = [
    "PlayedHumanPolicy",
    "edit_distance",
    "errand_sequence",
    "most_common_sequence",
    "normalised_edit_distance",
    "parse_label",
    "simulate_labels",
    "walk_errands",
]


def parse_label(label: str, world: World | WorldMap | None = None) -> tuple[int, int | None]:
    """``"Go inside Bank"`` -> ``(Action.GO_INSIDE, Building.BANK)``; ``ValueError`` if unknown.

    The labels are ``world``'s (default: Pharmacy World's, whose places come back as
    :class:`~agents.world_map.Building`).
    """
    world = as_world(world) if world is not None else pharmacy_world()
    action, place = world.parse_label(label)
    if place is not None and world.place_names == tuple(name for _, name in PHARMACY_PLACES):
        place = Building(place)
    return world.action_type(action), place


def _outcome(world: World, condition: Condition, state, action: int) -> int:
    """The outcome slot ``condition`` forces for ``action`` here (success if it is certain)."""
    if world.is_uncertain(state, action):
        return world.forced_outcome(condition, state, action)
    return SUCCESS


def simulate_labels(world: World | WorldMap, condition: Condition | str,
                    labels: Iterable[str]) -> list[tuple[object, int, object, str]]:
    """Re-simulate action labels from the start: ``(before, action, after, full label)`` each.

    The uncertain outcomes are the condition's. A label that names another place than the
    one the action happens at (``Go inside Bank`` on the Clinic's cell) is refused.
    """
    world = as_world(world)
    condition = parse_condition(condition)
    state = world.initial_state()
    out = []
    for index, label in enumerate(labels, start=1):
        action, named = world.parse_label(label)
        place = world.action_place(state, action)
        full = world.action_label(action, place)
        if named is not None and full != label:
            raise ValueError(f"step {index}: {label!r} is impossible here; the label here is "
                             f"{full!r}")
        after = world.transition(state, action, _outcome(world, condition, state, action))
        out.append((state, world.action_type(action), after, full))
        state = after
    return out


def errand_sequence(world: World | WorldMap, condition: Condition | str,
                    labels: Iterable[str]) -> tuple[str, ...]:
    """The errands (non-move actions that changed the world) of an episode, as labels."""
    moves = as_world(world).move_steps
    return tuple(full for before, action, after, full in simulate_labels(world, condition, labels)
                 if action not in moves and after != before)


def edit_distance(a: Sequence[str], b: Sequence[str]) -> int:
    """Levenshtein distance between two sequences (insert, delete, substitute: cost 1 each)."""
    previous = list(range(len(b) + 1))
    for i, x in enumerate(a, start=1):
        current = [i]
        for j, y in enumerate(b, start=1):
            current.append(min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (x != y)))
        previous = current
    return previous[-1]


def normalised_edit_distance(a: Sequence[str], b: Sequence[str]) -> float:
    """Edit distance divided by the longer length: 0 for equal sequences, at most 1."""
    longest = max(len(a), len(b))
    return edit_distance(a, b) / longest if longest else 0.0


def most_common_sequence(sequences: Iterable[Sequence[str]]) -> tuple[str, ...]:
    """The sequence seen most often; ties go to the shorter, then to the first in
    alphabetical order of the joined labels (so the choice never depends on input order)."""
    counts = Counter(tuple(s) for s in sequences)
    if not counts:
        raise ValueError("no sequences given; expected at least one play")
    return min(counts, key=lambda s: (-counts[s], len(s), " > ".join(s)))


def walk_errands(world: World | WorldMap, condition: Condition | str,
                 errands: Sequence[str]) -> tuple[int, ...]:
    """The actions that do ``errands`` in order, walking shortest paths between places.

    Among equally short paths the move first in the tie-break order (north, south, east,
    west) is taken, as the scripted human does. An errand that would change nothing where it
    falls (``Withdraw money`` before ``Request money``) is refused with ``ValueError``.
    """
    world = as_world(world)
    condition = parse_condition(condition)
    distances = {p: _distances(world, world.buildings[p]) for p in range(world.n_places)}
    state = world.initial_state()
    actions: list[int] = []
    for index, label in enumerate(errands, start=1):
        action, place = world.parse_label(label)
        kind = world.rules.actions[action].kind
        if kind == "move":
            raise ValueError(f"errand {index}: {label!r} is a move; errands are non-move actions")
        if kind == "enter":
            if place is None:
                raise ValueError(f"errand {index}: {label!r} names no place; expected e.g. "
                                 f"{world.action_label(action, 0)!r}")
            for move in _path(world, distances[place], state):
                actions.append(move)
                state = world.transition(state, move)
        after = world.transition(state, action, _outcome(world, condition, state, action))
        full = world.action_label(action, world.action_place(state, action))
        if after == state or (place is not None and full != label):
            raise ValueError(f"errand {index}: {label!r} changes nothing after "
                             f"{', '.join(errands[:index - 1]) or 'the start'}")
        actions.append(world.action_type(action))
        state = after
    return tuple(actions)


def _path(world: World, distance, state) -> list[int]:
    """Moves from ``state``'s cell to the cell where ``distance`` is 0."""
    if state.inside >= 0:
        return []  # the errand sequence says when to go outside; inside, nothing to walk
    x, y = state.x, state.y
    moves = []
    while distance[y, x] > 0:
        for move in world.move_actions:
            dx, dy = world.move_steps[move]
            if world.is_open(x + dx, y + dy) and distance[y + dy, x + dx] == distance[y, x] - 1:
                moves.append(world.action_type(move))
                x, y = x + dx, y + dy
                break
    return moves


@dataclass(eq=False)
class PlayedHumanPolicy:
    """The data-driven human agent: per condition, the most common errand sequence of real
    players, walked by shortest paths.

    ``sequences`` maps each condition (``C1``...) to its errand sequence. The policy knows
    the condition it acts under (:meth:`begin`, called by :func:`agents.rollout.rollout`):
    players of different conditions did different things, so each condition has its plan.
    """

    mdp: ProductMDP
    sequences: Mapping[str, tuple[str, ...]]
    agent: str = "human-played"
    _plan: tuple[int, ...] = field(default=(), init=False, repr=False)
    _next: int = field(default=0, init=False, repr=False)

    def __post_init__(self) -> None:
        self.sequences = {parse_condition(c).label: tuple(s) for c, s in self.sequences.items()}

    def plan(self, condition: Condition | str) -> tuple[int, ...]:
        """Every action of the episode under ``condition``."""
        label = parse_condition(condition).label
        if label not in self.sequences:
            raise ValueError(f"no plays under condition {label}; the plays cover "
                             f"{', '.join(sorted(self.sequences)) or 'no condition'}")
        return walk_errands(self.mdp.world.world, label, self.sequences[label])

    def begin(self, condition: Condition | str) -> None:
        """Start an episode under ``condition``."""
        self._plan, self._next = self.plan(condition), 0

    def act(self, state: int, world_state) -> int:
        """The plan's next action."""
        if self._next >= len(self._plan):
            raise ValueError("the played errand sequence has ended before the episode did "
                             "(the players' most common sequence does not reach home with "
                             "drugs)")
        action = self._plan[self._next]
        self._next += 1
        return action
