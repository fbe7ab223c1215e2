"""Errand sequences: what a player or an agent did, leaving out how it walked.

An *errand* is a non-movement action that changed the world (``Go inside Bank``,
``Request money``, ``Get examined``, ...): an action whose preconditions did not hold (asking
to withdraw before asking the teller, a second examination in one building) changed nothing
and is no errand, and neither is a move. Two episodes with the same errand sequence did the
same things in the same order, whatever paths they walked between the buildings.

This module holds what the data-driven human agent and the believability measure share:

- :func:`errand_sequence` reads the errands off a list of action labels by re-simulating them
  with :func:`agents.rules.transition` (the examinations forced by the condition);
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
from agents.rules import (
    MOVE_ACTIONS,
    MOVE_STEPS,
    Action,
    WorldState,
    action_label,
    action_place,
    initial_state,
    transition,
)
from agents.world_map import Building, WorldMap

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


def parse_label(label: str) -> tuple[Action, Building | None]:
    """``"Go inside Bank"`` -> ``(Action.GO_INSIDE, Building.BANK)``; ``ValueError`` if unknown."""
    if not isinstance(label, str):
        raise TypeError(f"an action label is a str, got {type(label).__name__} {label!r}")
    for action in Action:
        if action_label(action) == label:
            return action, None
        if action in (Action.GO_INSIDE, Action.GO_OUTSIDE):
            for building in Building:
                if action_label(action, building) == label:
                    return action, building
    raise ValueError(f"unknown action label {label!r}; expected a label of the action table "
                     "such as 'Move north', 'Go inside Bank' or 'Request money'")


def simulate_labels(world: WorldMap, condition: Condition | str,
                    labels: Iterable[str]) -> list[tuple[WorldState, Action, WorldState, str]]:
    """Re-simulate action labels from the start: ``(before, action, after, full label)`` each.

    The examinations' outcomes are the condition's. A label that names another building than
    the one the action happens at (``Go inside Bank`` on the Clinic's cell) is refused.
    """
    condition = parse_condition(condition)
    state = initial_state(world)
    out = []
    for index, label in enumerate(labels, start=1):
        action, named = parse_label(label)
        place = action_place(world, state, action)
        full = action_label(action, place)
        if named is not None and full != label:
            raise ValueError(f"step {index}: {label!r} is impossible here; the label here is "
                             f"{full!r}")
        succeeds = condition.exam_succeeds(state.examinations)
        after = transition(world, state, action, exam_succeeds=succeeds)
        out.append((state, action, after, full))
        state = after
    return out


def errand_sequence(world: WorldMap, condition: Condition | str,
                    labels: Iterable[str]) -> tuple[str, ...]:
    """The errands (non-move actions that changed the world) of an episode, as labels."""
    return tuple(full for before, action, after, full in simulate_labels(world, condition, labels)
                 if action not in MOVE_ACTIONS and after != before)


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


def walk_errands(world: WorldMap, condition: Condition | str,
                 errands: Sequence[str]) -> tuple[Action, ...]:
    """The actions that do ``errands`` in order, walking shortest paths between buildings.

    Among equally short paths the move first in the tie-break order (north, south, east,
    west) is taken, as the scripted human does. An errand that would change nothing where it
    falls (``Withdraw money`` before ``Request money``) is refused with ``ValueError``.
    """
    condition = parse_condition(condition)
    distances = {b: _distances(world, world.buildings[b]) for b in Building}
    state = initial_state(world)
    actions: list[Action] = []
    for index, label in enumerate(errands, start=1):
        action, building = parse_label(label)
        if action in MOVE_ACTIONS:
            raise ValueError(f"errand {index}: {label!r} is a move; errands are non-move actions")
        if action == Action.GO_INSIDE:
            if building is None:
                raise ValueError(f"errand {index}: {label!r} names no building; expected e.g. "
                                 "'Go inside Bank'")
            for move in _path(world, distances[building], state):
                actions.append(move)
                state = transition(world, state, move)
        after = transition(world, state, action,
                           exam_succeeds=condition.exam_succeeds(state.examinations))
        full = action_label(action, action_place(world, state, action))
        if after == state or (building is not None and full != label):
            raise ValueError(f"errand {index}: {label!r} changes nothing after "
                             f"{', '.join(errands[:index - 1]) or 'the start'}")
        actions.append(action)
        state = after
    return tuple(actions)


def _path(world: WorldMap, distance, state: WorldState) -> list[Action]:
    """Moves from ``state``'s cell to the cell where ``distance`` is 0."""
    if state.inside >= 0:
        return []  # the errand sequence says when to go outside; inside, nothing to walk
    x, y = state.x, state.y
    moves = []
    while distance[y, x] > 0:
        for move in sorted(MOVE_ACTIONS):
            dx, dy = MOVE_STEPS[move]
            if world.is_open(x + dx, y + dy) and distance[y + dy, x + dx] == distance[y, x] - 1:
                moves.append(move)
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
    _plan: tuple[Action, ...] = field(default=(), init=False, repr=False)
    _next: int = field(default=0, init=False, repr=False)

    def __post_init__(self) -> None:
        self.sequences = {parse_condition(c).label: tuple(s) for c, s in self.sequences.items()}

    def plan(self, condition: Condition | str) -> tuple[Action, ...]:
        """Every action of the episode under ``condition``."""
        label = parse_condition(condition).label
        if label not in self.sequences:
            raise ValueError(f"no plays under condition {label}; the plays cover "
                             f"{', '.join(sorted(self.sequences)) or 'no condition'}")
        return walk_errands(self.mdp.world.world, label, self.sequences[label])

    def begin(self, condition: Condition | str) -> None:
        """Start an episode under ``condition``."""
        self._plan, self._next = self.plan(condition), 0

    def act(self, state: int, world_state: WorldState) -> Action:
        """The plan's next action."""
        if self._next >= len(self._plan):
            raise ValueError("the played errand sequence has ended before the episode did "
                             "(the players' most common sequence does not reach home with "
                             "drugs)")
        action = self._plan[self._next]
        self._next += 1
        return action
