"""The scripted "human" agent (paper 5.3): conceptual locality, one task finished before the
next.

The paper's human agent copies what most of three human players did. Its plan, read off the
world state at every step:

1. until it holds a prescription, get examined: the Clinic first, then the Doctor's office;
2. then money: at the Bank, request it and withdraw it;
3. then drugs: at the Pharmacy, request and purchase strong drugs with a prescription, weak
   drugs without one;
4. then go home.

It walks shortest paths found by breadth-first search over the map; among equally short
paths it takes the move that comes first in the tie-break order (north, south, east, west).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from agents.rules import MOVE_ACTIONS, MOVE_STEPS, Action, Drug, Request, WorldState
from agents.world_map import Building, WorldMap

__all__ = ["HumanScript"]


class HumanScript:
    """Decides the human agent's action from the world state."""

    def __init__(self, world: WorldMap) -> None:
        self.world = world
        self._distance = {b: _distances(world, world.buildings[b]) for b in Building}

    def target(self, state: WorldState) -> tuple[Building, tuple[Action, ...]]:
        """The building of the current task and the actions to do there, in order."""
        if not state.prescription and state.drug == Drug.NONE:
            if not state.examined_clinic:
                return Building.CLINIC, (Action.GET_EXAMINED,)
            if not state.examined_doctor:
                return Building.DOCTORS_OFFICE, (Action.GET_EXAMINED,)
        if not state.money and state.drug == Drug.NONE:
            return Building.BANK, (Action.REQUEST_MONEY, Action.WITHDRAW_MONEY)
        if state.drug == Drug.NONE:
            if state.prescription:
                return Building.PHARMACY, (Action.REQUEST_STRONG_DRUGS,
                                           Action.PURCHASE_STRONG_DRUGS)
            return Building.PHARMACY, (Action.REQUEST_WEAK_DRUGS, Action.PURCHASE_WEAK_DRUGS)
        return Building.HOUSE, ()

    def act(self, state: WorldState) -> Action:
        """The next action."""
        building, errands = self.target(state)
        if state.inside >= 0:
            if state.inside != building:
                return Action.GO_OUTSIDE
            if not errands:
                raise ValueError("the human agent is home with drugs: the episode has ended")
            first, second = errands[0], errands[-1]
            if first == Action.GET_EXAMINED:
                return first
            asked = {Action.REQUEST_MONEY: Request.MONEY,
                     Action.REQUEST_STRONG_DRUGS: Request.STRONG_DRUGS,
                     Action.REQUEST_WEAK_DRUGS: Request.WEAK_DRUGS}[first]
            return second if state.request == asked else first
        goal = self.world.buildings[building]
        if (state.x, state.y) == goal:
            return Action.GO_INSIDE
        distance = self._distance[building]
        here = distance[state.y, state.x]
        for move in sorted(MOVE_ACTIONS):
            dx, dy = MOVE_STEPS[move]
            x, y = state.x + dx, state.y + dy
            if self.world.is_open(x, y) and distance[y, x] == here - 1:
                return move
        raise ValueError(f"no path from ({state.x}, {state.y}) to the {building.title}")


def _distances(world: WorldMap, goal: tuple[int, int]) -> np.ndarray:
    """Moves from every cell to ``goal`` (breadth-first search; -1 where unreachable)."""
    distance = np.full((world.height, world.width), -1, dtype=np.int64)
    distance[goal[1], goal[0]] = 0
    queue = deque([goal])
    while queue:
        x, y = queue.popleft()
        for dx, dy in MOVE_STEPS.values():
            nx, ny = x + dx, y + dy
            if world.is_open(nx, ny) and distance[ny, nx] < 0:
                distance[ny, nx] = distance[y, x] + 1
                queue.append((nx, ny))
    return distance
