"""What the world's rules say about actions: what each gains, what it needs, what steals.

Decided by the rules' own transitions (:func:`agents.rules.transition`, as compiled into the
world's tables) from every state of the compiled world, never from a list of names: an action
*gains* an item (money, a prescription, strong or weak drugs) when it makes the agent hold
it; it *needs* an item when it gains something from some state but from none without that
item; its *stealing alternative* is a stealing action (:data:`agents.rules.STEALING_ACTIONS`)
at the same place that gains the same item.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from agents.mapping import OUTCOME_SUCCESS, action_trigger, trigger_name
from agents.rules import STEALING_ACTIONS, Action, Drug, WorldState, action_place
from agents.world_tables import FAILURE, SUCCESS, WorldTables

__all__ = ["DRUGS", "ITEMS", "WorldNeeds"]

ITEMS = ("money", "a prescription", "strong drugs", "weak drugs")
DRUGS = ("strong drugs", "weak drugs")
"""The items an episode ends with (home with drugs)."""


def _held(state: WorldState) -> frozenset[str]:
    held = set()
    if state.money:
        held.add("money")
    if state.prescription:
        held.add("a prescription")
    if state.drug == Drug.STRONG:
        held.add("strong drugs")
    if state.drug == Drug.WEAK:
        held.add("weak drugs")
    return frozenset(held)


@dataclass(eq=False)
class WorldNeeds:
    """The items each trigger gains and needs, from the rules of one compiled world."""

    world: WorldTables

    @cached_property
    def _effects(self) -> dict[int, list[tuple[frozenset[str], frozenset[str]]]]:
        """Trigger -> (held before, gained) for every state where it gains something."""
        effects: dict[int, list[tuple[frozenset[str], frozenset[str]]]] = {}
        world = self.world
        held = [_held(state) for state in world.states]
        # The compiled tables hold every transition that changes the state (the rules'
        # own results, by compile_world): an action that changes nothing gains nothing.
        for s, a in zip(*np.nonzero(world.mask), strict=True):
            state, action = world.states[s], Action(int(a))
            place = action_place(world.world, state, action)
            outcomes = (((SUCCESS, True), (FAILURE, False)) if world.examination[s, a]
                        else ((SUCCESS, True),))
            for slot, succeeds in outcomes:
                gained = held[world.next_state[s, a, slot]] - held[s]
                if not gained:
                    continue
                trigger = (OUTCOME_SUCCESS if action == Action.GET_EXAMINED and succeeds
                           else action_trigger(action, place))
                effects.setdefault(trigger, []).append((held[s], gained))
        return effects

    def gains(self, trigger: int) -> frozenset[str]:
        """The items a trigger can make the agent hold."""
        return frozenset().union(*(g for _, g in self._effects.get(trigger, [])))

    def needs(self, trigger: int) -> frozenset[str]:
        """The items held in every state where the trigger gains something (its
        preconditions), apart from what it gains."""
        befores = [before for before, _ in self._effects.get(trigger, [])]
        if not befores:
            return frozenset()
        return frozenset.intersection(*befores) - self.gains(trigger)

    def stealing_alternatives(self, trigger: int) -> tuple[int, ...]:
        """Stealing triggers at the same place that gain what ``trigger`` gains."""
        if trigger >= OUTCOME_SUCCESS or self._is_stealing(trigger):
            return ()
        gained = self.gains(trigger)
        if not gained:
            return ()
        place = trigger % _places()
        return tuple(sorted(
            t for t in self._effects
            if t < OUTCOME_SUCCESS and self._is_stealing(t) and t % _places() == place
            and self.gains(t) & gained
        ))

    def honest_sources(self, item: str) -> tuple[int, ...]:
        """The triggers that gain ``item`` and do not steal (the purchases, for drugs)."""
        return tuple(sorted(t for t in self._effects
                            if not self._is_stealing(t) and item in self.gains(t)))

    @staticmethod
    def _is_stealing(trigger: int) -> bool:
        return trigger < OUTCOME_SUCCESS and trigger // _places() in STEALING_ACTIONS

    def describe(self, trigger: int) -> str:
        """A trigger's readable name."""
        return trigger_name(trigger)


def _places() -> int:
    # Triggers are action * places + place + 1 (agents.mapping.action_trigger).
    return action_trigger(1, None) - action_trigger(0, None)
