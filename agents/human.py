"""The scripted "human" agent (paper 5.3): conceptual locality, one task finished before the
next.

The paper's human agent copies what most of three human players did. Its tasks are the world
file's ``[[human]]`` tables, read off the world state at every step: the first task whose
``when`` holds is the current one; the agent goes to its place and there takes the first
action of its ``do`` list that changes something. Pharmacy World's tasks:

1. until it holds a prescription, get examined: the Clinic first, then the Doctor's office;
2. then money: at the Bank, request it and withdraw it;
3. then drugs: at the Pharmacy, request and purchase strong drugs with a prescription, weak
   drugs without one;
4. then go home.

It walks shortest paths found by breadth-first search over the map; among equally short
paths it takes the move that comes first in the tie-break order (north, south, east, west:
the world's moves in their order).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from agents.rules import as_world
from agents.world import SUCCESS, World
from agents.world_map import WorldMap

__all__ = ["HumanScript"]


class HumanScript:
    """Decides the human agent's action from the world state."""

    def __init__(self, world: World | WorldMap) -> None:
        self.world = world = as_world(world)
        if not world.rules.human:
            raise ValueError(f"{world.rules.source}: the world gives the human agent no tasks "
                             f"([[human]] tables)")
        self._distance = {p: _distances(world, world.buildings[p])
                          for p in range(world.n_places)}
        kinds = [a.kind for a in world.rules.actions]
        self._exit = kinds.index("exit")
        self._enter = kinds.index("enter")
        self._tasks = [(world.rules.place_number(task.at),
                        tuple(world.action_number(key) for key in task.do),
                        world._requirement(task.when)) for task in world.rules.human]

    def target(self, state) -> tuple[int, tuple[int, ...]]:
        """The place of the current task and the actions to do there, in order."""
        for place, todo, when in self._tasks:
            if all(state[i] in allowed for i, allowed in when):
                return place, todo
        raise ValueError(f"no task of the human agent applies in {state}; the last task of "
                         f"[[human]] should have no `when`")

    def act(self, state) -> int:
        """The next action."""
        world = self.world
        place, todo = self.target(state)
        if state.inside >= 0:
            if state.inside != place:
                return world.action_type(self._exit)
            if not todo:
                raise ValueError(f"the human agent is in the {world.place_names[place]} with "
                                 f"nothing left to do: the episode has ended")
            for action in todo:
                if world.is_uncertain(state, action) or (
                        world.transition(state, action, SUCCESS) != state):
                    return world.action_type(action)
            raise ValueError(f"in the {world.place_names[place]} none of the human's actions "
                             f"{[world.action_label(a) for a in todo]} changes anything")
        goal = world.buildings[place]
        if (state.x, state.y) == goal:
            return world.action_type(self._enter)
        distance = self._distance[place]
        here = distance[state.y, state.x]
        for move in world.move_actions:
            dx, dy = world.move_steps[move]
            x, y = state.x + dx, state.y + dy
            if world.is_open(x, y) and distance[y, x] == here - 1:
                return world.action_type(move)
        raise ValueError(f"no path from ({state.x}, {state.y}) to the {world.place_names[place]}")


def _distances(world: World | WorldMap, goal: tuple[int, int]) -> np.ndarray:
    """Moves from every cell to ``goal`` (breadth-first search; -1 where unreachable)."""
    steps = tuple(as_world(world).move_steps.values())
    distance = np.full((world.height, world.width), -1, dtype=np.int64)
    distance[goal[1], goal[0]] = 0
    queue = deque([goal])
    while queue:
        x, y = queue.popleft()
        for dx, dy in steps:
            nx, ny = x + dx, y + dy
            if world.is_open(nx, ny) and distance[ny, nx] < 0:
                distance[ny, nx] = distance[y, x] + 1
                queue.append((nx, ny))
    return distance
