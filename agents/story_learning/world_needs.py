"""What the world's rules say about actions: what each gains, what it needs, what steals.

Decided by the rules' own transitions (the world file's, as compiled into the world's
tables) from every state of the compiled world, never from a list of names: an action
*gains* an item (money, a prescription, strong or weak drugs in Pharmacy World) when it makes
the agent hold it; it *needs* an item when it gains something from some state but from none
without that item; its *stealing alternative* is a shortcut of the world file at the same
place that gains the same item. Items are named as reports speak of them (an item's
``called``, else its ``shown``, in the world file).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from agents.mapping import TriggerCodes, trigger_name
from agents.world_tables import FAILURE, SUCCESS, WorldTables

__all__ = ["WorldNeeds"]


@dataclass(eq=False)
class WorldNeeds:
    """The items each trigger gains and needs, from the rules of one compiled world."""

    world: WorldTables

    @cached_property
    def codes(self) -> TriggerCodes:
        """How the world numbers its triggers."""
        return TriggerCodes.of(self.world.world)

    @cached_property
    def _items(self) -> tuple[tuple[int, str, tuple], ...]:
        """(state field, how reports name it, the variable's values) of every item."""
        world = self.world.world
        fields = world.state_type._fields
        return tuple((fields.index(v.name), v.called or v.shown or v.name, v.values)
                     for v in world.rules.variables if v.item)

    def _held(self, state) -> frozenset[str]:
        held = set()
        for field, called, values in self._items:
            value = state[field]
            if values == (False, True):
                if value:
                    held.add(called)
            elif int(value):
                held.add(called.replace("{kind}", str(values[int(value)])))
        return frozenset(held)

    @cached_property
    def start_held(self) -> frozenset[str]:
        """The items held at the start (the agent need not gain them)."""
        return self._held(self.world.states[0])

    @cached_property
    def goal_items(self) -> tuple[str, ...]:
        """The items the goal is reached holding (Pharmacy World: ``strong drugs``, ``weak
        drugs``); none when the goal holds no item."""
        goal = self.world.world.rules.goal
        items = {v.name: v for v in self.world.world.rules.variables if v.item}
        if not goal.holding or goal.holding[0][0] not in items:
            return ()
        item = items[goal.holding[0][0]]
        called = item.called or item.shown or item.name
        return tuple(called if isinstance(v, bool) else called.replace("{kind}", str(v))
                     for v in goal.values)

    @cached_property
    def goal_place(self) -> int:
        """The number of the place the goal is reached in (Pharmacy World: the House)."""
        rules = self.world.world.rules
        return rules.place_number(rules.goal.at)

    def ends_errand(self, place: int | None, held: frozenset[str] | set[str]) -> bool:
        """Whether a teller at ``place`` (a number, None outside) holding the items ``held``
        has reached the goal: in its place, holding one of :attr:`goal_items` (never for a
        goal that holds no item: items are all a story's reading keeps)."""
        return place == self.goal_place and not held.isdisjoint(self.goal_items)

    @cached_property
    def goal_item(self) -> str:
        """The goal's item, whatever its kind (``drugs``)."""
        goal = self.world.world.rules.goal
        item = self.world.world.rules.variable(goal.holding[0][0])
        called = item.called or item.shown or item.name
        return called.replace("{kind} ", "").replace("{kind}", "").strip()

    @cached_property
    def _effects(self) -> dict[int, list[tuple[frozenset[str], frozenset[str]]]]:
        """Trigger -> (held before, gained) for every state where it gains something."""
        effects: dict[int, list[tuple[frozenset[str], frozenset[str]]]] = {}
        tables, codes = self.world, self.codes
        held = [self._held(state) for state in tables.states]
        # The compiled tables hold every transition that changes the state (the rules'
        # own results, by compile_world): an action that changes nothing gains nothing.
        for s, a in zip(*np.nonzero(tables.mask), strict=True):
            state, action = tables.states[s], int(a)
            place = tables.world.action_place(state, action)
            uncertain = bool(tables.examination[s, a])
            outcomes = ((SUCCESS, True), (FAILURE, False)) if uncertain else ((SUCCESS, True),)
            for slot, succeeds in outcomes:
                gained = held[tables.next_state[s, a, slot]] - held[s]
                if not gained:
                    continue
                trigger = (codes.outcome(action, SUCCESS) if uncertain and succeeds
                           else codes.action(action, place))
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
        if trigger >= self.codes.success or self._is_stealing(trigger):
            return ()
        gained = self.gains(trigger)
        if not gained:
            return ()
        places = self.codes.places
        return tuple(sorted(
            t for t in self._effects
            if t < self.codes.success and self._is_stealing(t) and t % places == trigger % places
            and self.gains(t) & gained
        ))

    def honest_sources(self, item: str) -> tuple[int, ...]:
        """The triggers that gain ``item`` and do not steal (the purchases, for drugs)."""
        return tuple(sorted(t for t in self._effects
                            if not self._is_stealing(t) and item in self.gains(t)))

    def _is_stealing(self, trigger: int) -> bool:
        return (trigger < self.codes.success
                and self.codes.split(trigger)[0] in self.world.world.shortcut_actions)

    def needed_items(self) -> tuple[str, ...]:
        """The items some honest action needs, in the world file's order, apart from those
        held from the start (Pharmacy World: money, a prescription)."""
        needed = frozenset().union(*(self.needs(t) for t in self._effects
                                     if not self._is_stealing(t)))
        named = [self._held_names(called, values) for _, called, values in self._items]
        return tuple(n for names in named for n in names
                     if n in needed and n not in self.start_held)

    @staticmethod
    def _held_names(called: str, values: tuple) -> tuple[str, ...]:
        """The names a held item has: one for a flag, one per kind."""
        if values == (False, True):
            return (called,)
        return tuple(called.replace("{kind}", str(v)) for v in values[1:])

    def describe(self, trigger: int) -> str:
        """A trigger's readable name."""
        return trigger_name(trigger, self.world.world)
