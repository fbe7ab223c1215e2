"""A world compiled to arrays over its reachable states, for fast learning code.

Every reachable state of a :class:`~agents.world.World` gets a number (the start state is 0).
Each action has two outcome slots: slot 0 is what happens when an uncertain action succeeds
(and the only slot of every other action, with probability 1), slot 1 when it fails.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.conditions import Condition
from agents.rules import as_world
from agents.world import FAILURE, SUCCESS, World
from agents.world_file import refusal
from agents.world_map import WorldMap

__all__ = ["WorldTables", "compile_world", "SUCCESS", "FAILURE"]


@dataclass(frozen=True, eq=False)
class WorldTables:
    """Transition tables of the world alone (no story), indexed ``[state, action, outcome]``."""

    world: World
    """The world compiled (it answers as its map does, too)."""
    states: tuple[Any, ...]
    index: dict[Any, int]
    next_state: np.ndarray
    """int32 ``[S, A, 2]``: the next state's number (the same state where nothing changes)."""
    probability: np.ndarray
    """float64 ``[S, A, 2]``: probability of each outcome slot."""
    mask: np.ndarray
    """bool ``[S, A]``: the action is available and changes the state."""
    examination: np.ndarray
    """bool ``[S, A]``: the action is uncertain here (two outcomes; Pharmacy World's
    examination)."""
    terminal: np.ndarray
    """bool ``[S]``: the goal (inside the House holding drugs)."""
    goal_value: np.ndarray
    """int8 ``[S]``: in a goal state, 1 + the position of the held value among the goal's
    (Pharmacy World: the :class:`~agents.rules.Drug` held), else 0."""
    failure_probability: float | None
    """The probability every uncertain action fails, when they share one (None otherwise)."""

    @property
    def n_states(self) -> int:
        """Number of reachable world states."""
        return len(self.states)

    def forced_outcome(self, condition: Condition) -> np.ndarray:
        """int8 ``[S, A]``: the outcome slot an uncertain action takes under ``condition``
        (0 where the action is certain)."""
        forced = np.zeros(self.mask.shape, dtype=np.int8)
        for s, a in zip(*np.nonzero(self.examination), strict=True):
            forced[s, a] = self.world.forced_outcome(condition, self.states[s], int(a))
        return forced

    def naive_reward(self, goal_strong: float = 10.0, goal_weak: float = 10.0,
                     step: float = -1.0) -> np.ndarray:
        """float64 ``[S, A, 2]``: the baseline's reward, the goal's value on reaching it:
        ``goal_strong`` for the goal's first value, ``goal_weak`` for the others."""
        goal = np.where(self.goal_value == 1, goal_strong,
                        np.where(self.goal_value >= 2, goal_weak, step))
        return goal[self.next_state]


def compile_world(world: World | WorldMap,
                  failure_probability: float | None = None) -> WorldTables:
    """Enumerate the reachable states by breadth-first search over the world's transition.

    ``failure_probability`` replaces every uncertain action's (None: the world file's). A
    :class:`~agents.world_map.WorldMap` is Pharmacy World on that map. A world whose goal no
    sequence of actions reaches is refused with ``ValueError``, before any training.
    """
    world = as_world(world)
    if failure_probability is not None and not 0.0 <= failure_probability <= 1.0:
        raise ValueError(
            f"failure_probability must lie in [0, 1], got {failure_probability!r}"
        )
    n_actions = world.n_actions
    fail = [failure_probability if failure_probability is not None
            else world.rules.actions[a].failure_probability for a in range(n_actions)]
    start = world.initial_state()
    states: list = [start]
    index = {start: 0}
    edges: list[tuple[int, int, int, int]] = []  # (state, action, outcome, next)
    exams: list[tuple[int, int]] = []
    queue = deque([start])
    uncertain = world.uncertain_actions
    while queue:
        state = queue.popleft()
        s = index[state]
        for action in world.valid_actions(state):
            exam = action in uncertain and world.is_uncertain(state, action)
            if exam:
                exams.append((s, action))
            for outcome in (SUCCESS, FAILURE) if exam else (SUCCESS,):
                nxt = world.transition(state, action, outcome)
                if nxt not in index:
                    index[nxt] = len(states)
                    states.append(nxt)
                    queue.append(nxt)
                edges.append((s, action, outcome, index[nxt]))

    n = len(states)
    next_state = np.repeat(np.arange(n, dtype=np.int32), n_actions * 2).reshape(n, n_actions, 2)
    probability = np.zeros((n, n_actions, 2))
    probability[:, :, SUCCESS] = 1.0
    mask = np.zeros((n, n_actions), dtype=bool)
    examination = np.zeros((n, n_actions), dtype=bool)
    for s, a, outcome, nxt in edges:
        next_state[s, a, outcome] = nxt
        mask[s, a] = True
    for s, a in exams:
        examination[s, a] = True
        probability[s, a] = (1.0 - fail[a], fail[a])
    # Deterministic actions: slot 1 mirrors slot 0 so that any outcome index is safe to read.
    deterministic = ~examination
    next_state[:, :, FAILURE] = np.where(deterministic, next_state[:, :, SUCCESS],
                                         next_state[:, :, FAILURE])
    terminal = np.array([world.is_terminal(s) for s in states])
    if not terminal.any():
        goal = world.rules.goal
        raise refusal(world.rules, ["goal"], f"no sequence of actions reaches the goal (inside "
                                             f"the {goal.at}{_holding_text(goal)}) from the "
                                             f"start; {n} states are reachable")
    goal_value = np.array([world.goal_value(s) for s in states], dtype=np.int8)
    shared = {fail[a] for a in uncertain}
    return WorldTables(
        world=world,
        states=tuple(states),
        index=index,
        next_state=next_state,
        probability=probability,
        mask=mask,
        examination=examination,
        terminal=terminal,
        goal_value=goal_value,
        failure_probability=(float(failure_probability) if failure_probability is not None
                             else float(shared.pop()) if len(shared) == 1 else None),
    )


def _holding_text(goal) -> str:
    held = [f"{name} {' or '.join(sorted(map(str, allowed)))}" for name, allowed in goal.holding]
    return f" holding {', '.join(held)}" if held else ""
