"""A world: the rules of a world file on a map, and everything asked of them.

:class:`World` answers what the agent can do where it is and what each action does: the start,
the actions available, their labels, the transition, the goal, the uncertain outcomes and the
conditions that fix them, the shortcuts, what the agent carries in words, and the words a
story may use for each action. The Gymnasium environment steps through
:meth:`World.transition` and :mod:`agents.world_tables` compiles it into tables, so the two
cannot disagree.

The rule, stated once: outside, a move goes one cell unless a wall or the grid's edge is in
the way, and going inside works on a place's entrance cell; inside a place, going outside
and the place's own actions are available. An action whose requirements hold takes its
effects (an uncertain action adds those of its outcome); one whose requirements do not hold,
or that is not available, leaves the state unchanged (and costs a step). The action mask
marks the available actions that would change the state. Nothing changes once the goal is
reached.

Tie-break order: wherever values tie (within :data:`TIE_TOLERANCE`), the action with the
lowest number wins (the order of the world file). The exact solver, the human agent's path
search and the greedy readout of learned values all use it.

A world stands wherever a map did: it answers the :class:`~agents.world_map.WorldMap`
questions (``width``, ``is_open``, ``buildings``, ``text`` ...) from its map.
"""

from __future__ import annotations

import re
from collections import namedtuple
from enum import IntEnum
from typing import Any, NamedTuple, get_type_hints

from agents.world_map import WorldMap
from agents.world_rules import OUTCOMES, ActionRule, WorldRules

__all__ = ["FAILURE", "SUCCESS", "TIE_TOLERANCE", "World", "value_member_name"]

SUCCESS, FAILURE = 0, 1
"""Outcome slots: an uncertain action's success, its failure (certain actions use 0)."""
TIE_TOLERANCE = 1e-6
"""Values closer than this count as tied; the lower action number then wins."""
_FIXED_FIELDS = ("x", "y", "inside")


def value_member_name(value: str) -> str:
    """The enum member of a value name: ``strong drugs`` -> ``STRONG_DRUGS``."""
    return re.sub(r"[^A-Z0-9]+", "_", value.upper()).strip("_")


def _class_name(variable: str) -> str:
    return "".join(part.capitalize() for part in variable.split("_"))


class _Grounded(NamedTuple):
    """One action at one place: the state fields it needs and what each outcome writes."""

    requires: tuple[tuple[int, frozenset], ...]
    effects: tuple[tuple[tuple[int, Any], ...], tuple[tuple[int, Any], ...]]


class World:
    """The rules of a world file on a map (see the module's docstring for the rule).

    ``state_type`` is the state's class: a ``NamedTuple`` whose fields are ``x``, ``y``,
    ``inside`` and then the world's variables, in order; a flag holds a ``bool``, any other
    variable an ``IntEnum`` of its values (``value_types``, by variable; default: the class's
    annotations).
    ``action_type`` is an ``IntEnum`` of the actions, named by their keys in capitals. Without
    them both are made from the rules (:mod:`agents.rules` has Pharmacy World's).
    """

    def __init__(self, rules: WorldRules, world_map: WorldMap,
                 state_type: type | None = None,
                 action_type: type[IntEnum] | None = None,
                 value_types: dict[str, type[IntEnum]] | None = None) -> None:
        self.rules = rules
        self.map = world_map
        members = [(value_member_name(a.key), i) for i, a in enumerate(rules.actions)]
        if action_type is None:
            action_type = IntEnum("Action", members)
        elif [(m.name, int(m)) for m in action_type] != members:
            raise ValueError(f"{action_type.__name__} is not the world's actions {members}")
        self.action_type: type[IntEnum] = action_type
        """The actions as an ``IntEnum`` named by their keys (``WITHDRAW_MONEY``)."""
        names = tuple(v.name for v in rules.variables)
        if state_type is None:
            state_type = namedtuple("WorldState", (*_FIXED_FIELDS, *names))
            enums = {v.name: IntEnum(_class_name(v.name),
                                     [(value_member_name(x), i) for i, x in enumerate(v.values)])
                     for v in rules.variables if not v.flag}
        else:
            if tuple(state_type._fields) != (*_FIXED_FIELDS, *names):
                raise ValueError(f"state type {state_type.__name__} has fields "
                                 f"{state_type._fields}; the world's state is "
                                 f"{(*_FIXED_FIELDS, *names)}")
            hints = value_types if value_types is not None else get_type_hints(state_type)
            enums = {v.name: hints[v.name] for v in rules.variables if not v.flag}
            for v in rules.variables:
                if not v.flag and [m.name for m in enums[v.name]] != [
                        value_member_name(x) for x in v.values]:
                    raise ValueError(f"{enums[v.name].__name__} is not the values of "
                                     f"{v.name!r}: {v.values}")
        self.state_type = state_type
        self.value_types: dict[str, type[IntEnum]] = enums
        self._field = {name: i for i, name in enumerate(state_type._fields)}
        self.n_actions = len(rules.actions)
        self.place_names = tuple(p.name for p in rules.places)
        self.move_steps = {i: a.step for i, a in enumerate(rules.actions) if a.kind == "move"}
        self.move_actions = tuple(sorted(self.move_steps))
        self.shortcut_actions = frozenset(i for i, a in enumerate(rules.actions)
                                          if a.shortcut_for is not None)
        self.uncertain_actions = frozenset(i for i, a in enumerate(rules.actions) if a.uncertain)
        self._kinds = tuple(a.kind for a in rules.actions)
        self._grounded = self._ground()
        self._at: dict[int | None, tuple[int, ...]] = {
            None: tuple(i for i, kind in enumerate(self._kinds) if kind in ("move", "enter"))}
        for place in range(len(rules.places)):
            self._at[place] = tuple(i for i in range(self.n_actions)
                                    if (place, i) in self._grounded
                                    and self._kinds[i] != "enter")
        goal = rules.goal
        self._goal_place = rules.place_number(goal.at)
        self._goal_holding = self._requirement(goal.holding)
        first = goal.holding[0][0] if goal.holding else None
        self._goal_field = None if first is None else self._field[first]
        self._goal_values = tuple(self._value(first, v) for v in goal.values) if first else ()
        self._counted = {i: tuple(self._field[name] for name in a.counted_by)
                         for i, a in enumerate(rules.actions) if a.uncertain}
        self._start = self.state_type(*self.map.buildings[rules.place_number(rules.start)],
                                      rules.place_number(rules.start),
                                      *(self._value(v.name, v.initial) for v in rules.variables))

    # -- the map's questions, answered from the map -----------------------------------------
    @property
    def width(self) -> int:
        """The grid's width in cells."""
        return self.map.width

    @property
    def height(self) -> int:
        """The grid's height in cells."""
        return self.map.height

    @property
    def walls(self) -> frozenset[tuple[int, int]]:
        """The wall cells."""
        return self.map.walls

    @property
    def buildings(self) -> tuple[tuple[int, int], ...]:
        """The entrance cell of each place, by number."""
        return self.map.buildings

    @property
    def text(self) -> str:
        """The map's text (what a replay records)."""
        return self.map.text

    def is_open(self, x: int, y: int) -> bool:
        """Whether the agent may stand on cell (x, y)."""
        return self.map.is_open(x, y)

    def building_at(self, x: int, y: int) -> int | None:
        """The number of the place whose entrance is at (x, y), if any."""
        return self.map.building_at(x, y)

    def rows(self) -> list[str]:
        """The grid as rows of map characters."""
        return self.map.rows()

    def on_map(self, world_map: WorldMap) -> World:
        """These rules on another map (of the same places)."""
        if world_map.letters != self.map.letters:
            raise ValueError(f"the map's places {world_map.letters} are not the world's "
                             f"{self.map.letters}")
        return World(self.rules, world_map, self.state_type, self.action_type,
                     self.value_types)

    # -- names -------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The world's name (``Pharmacy World``)."""
        return self.rules.name

    @property
    def n_places(self) -> int:
        """How many places the world has."""
        return len(self.place_names)

    def action_number(self, key: str) -> int:
        """The number of the action the file calls ``key`` (``withdraw_money``)."""
        return self.rules.number(key)

    def action_label(self, action: int, place: int | None = None) -> str:
        """The label of an action, e.g. ``Go inside Bank``; going inside and outside name
        ``place`` (without it the bare ``Go inside``: an attempt where there is no place)."""
        rule = self.rules.actions[action]
        if rule.kind in ("enter", "exit") and place is not None:
            return f"{rule.label} {self.place_names[place]}"
        return rule.label

    def parse_label(self, label: str) -> tuple[int, int | None]:
        """``"Go inside Bank"`` -> (the action's number, the Bank's); ``ValueError`` if none."""
        if not isinstance(label, str):
            raise TypeError(f"an action label is a str, got {type(label).__name__} {label!r}")
        for number, rule in enumerate(self.rules.actions):
            if rule.label == label:
                return number, None
            if rule.kind in ("enter", "exit"):
                for place, name in enumerate(self.place_names):
                    if f"{rule.label} {name}" == label:
                        return number, place
        examples = ", ".join(repr(self.action_label(a, 0)) for a in range(min(3,
                                                                              self.n_actions)))
        raise ValueError(f"unknown action label {label!r}; expected a label of "
                         f"{self.name}'s actions such as {examples}")

    def event_words(self) -> dict[str, tuple[str, ...]]:
        """The phrases a story may use for each action and outcome, by label.

        Keys are the labels a mapping names: every action at each place where its label
        changes (``Go inside Bank``), ``Get examined``, and each uncertain outcome as
        ``<label>: <outcome>`` (``Get examined: success``). Each value starts with the label
        itself in lower case; a ``{place}`` in an action's words stands for each of the place's
        words (``the bank``).
        """
        words: dict[str, tuple[str, ...]] = {}
        for rule in self.rules.actions:
            if rule.kind in ("enter", "exit"):
                extra = dict(rule.words_at)
                for place in self.rules.places:
                    phrases = [f"{rule.label} {place.name}".lower()]
                    phrases += [w.replace("{place}", n) for w in rule.words for n in place.words]
                    phrases += extra.get(place.name, ())
                    words[f"{rule.label} {place.name}"] = _unique(phrases)
            else:
                words[rule.label] = _unique([rule.label.lower(), *rule.words])
            for outcome in rule.outcomes or ():
                words[f"{rule.label}: {outcome.name}"] = _unique(outcome.words)
        return words

    def story_sentences(self) -> dict[str, tuple[str, ...]]:
        """The whole sentences a storyteller would write for each action and outcome, by
        the labels of :meth:`event_words` (the file's ``says`` and ``says_at``): the actions
        in the file's order, each going inside or outside at the places its ``says_at``
        lists, then each uncertain outcome (``Get examined: success``). Actions without
        sentences are left out; :attr:`WorldRules.nothing_says` is what is no action."""
        sentences: dict[str, tuple[str, ...]] = {}
        for rule in self.rules.actions:
            if rule.kind in ("enter", "exit"):
                for place, says in rule.says_at:
                    sentences[f"{rule.label} {place}"] = says
            elif rule.says:
                sentences[rule.label] = rule.says
        for rule in self.rules.actions:
            for outcome in rule.outcomes or ():
                if outcome.says:
                    sentences[f"{rule.label}: {outcome.name}"] = outcome.says
        return sentences

    # -- states ------------------------------------------------------------------------------
    def initial_state(self) -> Any:
        """The start of every episode: inside the start place, every variable at its first
        value."""
        return self._start

    def is_terminal(self, state) -> bool:
        """Whether ``state`` is the goal (the episode has ended)."""
        if state[2] != self._goal_place:
            return False
        return all(state[i] in allowed for i, allowed in self._goal_holding)

    def goal_value(self, state) -> int:
        """0 unless ``state`` is the goal, else 1 + the position of the held value among the
        goal's values (Pharmacy World: 1 strong drugs, 2 weak drugs)."""
        if not self.is_terminal(state):
            return 0
        if self._goal_field is None:
            return 1
        return 1 + self._goal_values.index(state[self._goal_field])

    def inventory_text(self, state) -> str:
        """What the agent carries, in words: ``money, prescription`` or ``nothing``."""
        held = []
        for variable in self.rules.variables:
            if not variable.item:
                continue
            value = state[self._field[variable.name]]
            shown = variable.shown or variable.name.replace("_", " ")
            if variable.flag and value:
                held.append(shown)
            elif not variable.flag and int(value) != 0:
                held.append(shown.replace("{kind}", str(variable.values[int(value)])))
        return ", ".join(held) or "nothing"

    def place_of(self, state) -> int | None:
        """The place the agent is inside, or None outside."""
        return None if state[2] < 0 else int(state[2])

    def value_name(self, state, variable: str):
        """A variable's value in ``state`` as the file writes it (``strong``, ``True``)."""
        value = state[self._field[variable]]
        rule = self.rules.variable(variable)
        return bool(value) if rule.flag else rule.values[int(value)]

    # -- actions -----------------------------------------------------------------------------
    def actions_at(self, place: int | None) -> tuple[int, ...]:
        """The actions that exist where the agent is (outside: ``None``), in tie-break order."""
        return self._at[None if place is None else int(place)]

    def action_place(self, state, action: int) -> int | None:
        """Where ``action`` happens: the place entered (going inside), the place the agent is
        in, or None outside."""
        if self._kinds[action] == "enter":
            return self.map.building_at(state[0], state[1])
        return None if state[2] < 0 else int(state[2])

    def is_uncertain(self, state, action: int) -> bool:
        """Whether ``action`` in ``state`` draws an outcome (its requirements hold here)."""
        if action not in self.uncertain_actions or state[2] < 0:
            return False
        grounded = self._grounded.get((state[2], action))
        return grounded is not None and all(state[i] in allowed
                                            for i, allowed in grounded.requires)

    def outcomes_before(self, state, action: int) -> int:
        """How many outcomes of ``action`` the episode has drawn (its ``counted_by`` flags)."""
        return sum(1 for i in self._counted.get(action, ()) if state[i])

    def forced_outcome(self, condition, state, action: int) -> int:
        """The outcome slot ``condition`` (``C1`` or a :class:`~agents.conditions.Condition`)
        fixes for ``action`` in ``state``: :data:`SUCCESS` or :data:`FAILURE`."""
        label = getattr(condition, "label", condition)
        rule = self.rules.condition(label)
        if rule is None:
            raise ValueError(f"{self.name} has no condition {label!r}; it has "
                             f"{', '.join(c.label for c in self.rules.conditions) or 'none'}")
        name = rule.outcome(self.rules.actions[action].key, self.outcomes_before(state, action))
        return OUTCOMES.index(name)

    def condition_description(self, condition) -> str:
        """One line for people: what ``condition`` fixes."""
        label = getattr(condition, "label", condition)
        rule = self.rules.condition(label)
        return rule.description if rule is not None else "nothing is uncertain"

    def transition(self, state, action: int, outcome: int = SUCCESS):
        """The state after ``action``; ``outcome`` decides an uncertain action's outcome (and
        is ignored otherwise). An action whose requirements do not hold returns ``state``."""
        if self.is_terminal(state):
            return state
        kind = self._kinds[action]
        inside = state[2]
        if inside < 0:
            if kind == "move":
                dx, dy = self.move_steps[action]
                x, y = state[0] + dx, state[1] + dy
                if self.map.is_open(x, y):
                    return state._replace(x=x, y=y)
                return state
            if kind != "enter":
                return state
            inside = self.map.building_at(state[0], state[1])
            if inside is None:
                return state
        elif kind in ("move", "enter"):
            return state
        grounded = self._grounded.get((inside, action))
        if grounded is None:
            return state
        for i, allowed in grounded.requires:
            if state[i] not in allowed:
                return state
        values = list(state)
        for i, value in grounded.effects[outcome]:
            values[i] = value
        return self.state_type._make(values)

    def valid_actions(self, state) -> tuple[int, ...]:
        """The action mask as a tuple: actions available here that would change the state."""
        place = None if state[2] < 0 else int(state[2])
        return tuple(
            action for action in self.actions_at(place)
            if self.transition(state, action, SUCCESS) != state
            or (action in self.uncertain_actions
                and self.transition(state, action, FAILURE) != state)
        )

    # -- compiling the rules -----------------------------------------------------------------
    def _value(self, variable: str, value):
        """The state's value for a value as the file writes it."""
        rule = self.rules.variable(variable)
        if rule.flag:
            return bool(value)
        return self.value_types[variable](rule.values.index(value))

    def _requirement(self, requirement) -> tuple[tuple[int, frozenset], ...]:
        return tuple((self._field[name], frozenset(self._value(name, v) for v in allowed))
                     for name, allowed in requirement)

    def _assignment(self, assignment) -> tuple[tuple[int, Any], ...]:
        return tuple((self._field[name], self._value(name, value)) for name, value in assignment)

    def _ground(self) -> dict[tuple[int, int], _Grounded]:
        """(place, action) -> what the action needs and does there (going inside: at the
        place's entrance)."""
        grounded = {}
        places = range(len(self.rules.places))
        for number, rule in enumerate(self.rules.actions):
            if rule.kind == "move":
                continue
            by_place = dict(rule.rules)
            for place in places:
                here = by_place.get(None) or by_place.get(self.rules.places[place].name)
                if here is None:
                    continue
                inside = ((2, place),) if rule.kind == "enter" else (
                    ((2, -1),) if rule.kind == "exit" else ())
                base = inside + self._assignment(here.effects)
                grounded[place, number] = _Grounded(
                    self._requirement(here.requires), _outcome_effects(self, rule, base))
        return grounded


def _outcome_effects(world: World, rule: ActionRule, base):
    if rule.outcomes is None:
        return base, base
    return tuple(base + world._assignment(outcome.effects) for outcome in rule.outcomes)


def _unique(items) -> tuple[str, ...]:
    return tuple(dict.fromkeys(items))
