"""Pharmacy World compiled to arrays over its reachable states, for fast learning code.

Every reachable :class:`~agents.rules.WorldState` gets a number (the start state is 0).
Each action has two outcome slots: slot 0 is what happens when an examination succeeds (and
the only slot of every other action, with probability 1), slot 1 when it fails.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from agents.conditions import Condition
from agents.rules import (
    Action,
    Drug,
    WorldState,
    initial_state,
    is_examination,
    is_terminal,
    transition,
    valid_actions,
)
from agents.world_map import WorldMap

__all__ = ["WorldTables", "compile_world", "SUCCESS", "FAILURE", "N_ACTIONS"]

SUCCESS, FAILURE = 0, 1
N_ACTIONS = len(Action)


@dataclass(frozen=True, eq=False)
class WorldTables:
    """Transition tables of the world alone (no story), indexed ``[state, action, outcome]``."""

    world: WorldMap
    states: tuple[WorldState, ...]
    index: dict[WorldState, int]
    next_state: np.ndarray
    """int32 ``[S, A, 2]``: the next state's number (the same state where nothing changes)."""
    probability: np.ndarray
    """float64 ``[S, A, 2]``: probability of each outcome slot."""
    mask: np.ndarray
    """bool ``[S, A]``: the action is available and changes the state."""
    examination: np.ndarray
    """bool ``[S, A]``: the action is an examination (two outcomes)."""
    terminal: np.ndarray
    """bool ``[S]``: inside the House holding drugs."""
    goal_drug: np.ndarray
    """int8 ``[S]``: the :class:`~agents.rules.Drug` held in a terminal state, else 0."""
    failure_probability: float

    @property
    def n_states(self) -> int:
        """Number of reachable world states."""
        return len(self.states)

    def forced_outcome(self, condition: Condition) -> np.ndarray:
        """int8 ``[S]``: the outcome slot an examination takes in ``state`` under ``condition``."""
        return np.array(
            [SUCCESS if condition.exam_succeeds(s.examinations) else FAILURE
             for s in self.states],
            dtype=np.int8,
        )

    def naive_reward(self, goal_strong: float = 10.0, goal_weak: float = 10.0,
                     step: float = -1.0) -> np.ndarray:
        """float64 ``[S, A, 2]``: the baseline's reward, the goal's value on reaching home."""
        goal = np.where(self.goal_drug == Drug.STRONG, goal_strong,
                        np.where(self.goal_drug == Drug.WEAK, goal_weak, step))
        return goal[self.next_state]


def compile_world(world: WorldMap, failure_probability: float = 0.25) -> WorldTables:
    """Enumerate the reachable states by breadth-first search over :func:`transition`."""
    if not 0.0 <= failure_probability <= 1.0:
        raise ValueError(
            f"failure_probability must lie in [0, 1], got {failure_probability!r}"
        )
    start = initial_state(world)
    states: list[WorldState] = [start]
    index = {start: 0}
    edges: list[tuple[int, int, int, int]] = []  # (state, action, outcome, next)
    exams: list[tuple[int, int]] = []
    queue = deque([start])
    while queue:
        state = queue.popleft()
        s = index[state]
        for action in valid_actions(world, state):
            exam = is_examination(state, action)
            if exam:
                exams.append((s, int(action)))
            for outcome in (SUCCESS, FAILURE) if exam else (SUCCESS,):
                nxt = transition(world, state, action, exam_succeeds=outcome == SUCCESS)
                if nxt not in index:
                    index[nxt] = len(states)
                    states.append(nxt)
                    queue.append(nxt)
                edges.append((s, int(action), outcome, index[nxt]))

    n = len(states)
    next_state = np.repeat(np.arange(n, dtype=np.int32), N_ACTIONS * 2).reshape(n, N_ACTIONS, 2)
    probability = np.zeros((n, N_ACTIONS, 2))
    probability[:, :, SUCCESS] = 1.0
    mask = np.zeros((n, N_ACTIONS), dtype=bool)
    examination = np.zeros((n, N_ACTIONS), dtype=bool)
    for s, a, outcome, nxt in edges:
        next_state[s, a, outcome] = nxt
        mask[s, a] = True
    for s, a in exams:
        examination[s, a] = True
        probability[s, a] = (1.0 - failure_probability, failure_probability)
    # Deterministic actions: slot 1 mirrors slot 0 so that any outcome index is safe to read.
    deterministic = ~examination
    next_state[:, :, FAILURE] = np.where(deterministic, next_state[:, :, SUCCESS],
                                         next_state[:, :, FAILURE])
    terminal = np.array([is_terminal(s) for s in states])
    goal_drug = np.array([int(s.drug) if is_terminal(s) else 0 for s in states], dtype=np.int8)
    return WorldTables(
        world=world,
        states=tuple(states),
        index=index,
        next_state=next_state,
        probability=probability,
        mask=mask,
        examination=examination,
        terminal=terminal,
        goal_drug=goal_drug,
        failure_probability=float(failure_probability),
    )
