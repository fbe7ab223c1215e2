"""What a world file says, checked and typed: places, items and variables, actions, the goal,
the conditions, the shortcuts, the human's tasks and the words for story events.

Nothing here depends on the map; :class:`agents.world.World` puts these rules on a map and
answers what happens. The file format and its validation live in :mod:`agents.world_file`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "ActionRule",
    "ConditionRule",
    "Goal",
    "HumanTask",
    "Outcome",
    "Place",
    "PlaceRule",
    "Requirement",
    "Variable",
    "WorldRules",
    "KINDS",
    "OUTCOMES",
]

KINDS = ("move", "enter", "exit", "act")
"""Kinds of action: a move outside, going inside a place from its entrance, going outside,
and an action taken inside a place (the default)."""
OUTCOMES = ("success", "failure")
"""The two outcomes of an uncertain action, in the order of the tables' outcome slots."""

Value = bool | str
"""A variable's value as the file writes it: a flag's ``true``/``false`` or a value's name."""
Requirement = tuple[tuple[str, frozenset[Value]], ...]
"""Variable -> the values it must have (any of them)."""
Assignment = tuple[tuple[str, Value], ...]
"""Variable -> the value it takes."""


@dataclass(frozen=True)
class Place:
    """A place the agent can be inside; its entrance is the cell of its letter on the grid."""

    name: str
    """The name as labels write it (``Doctor's office``)."""
    letter: str
    colour: str | None = None
    """Its colour in pictures (``#rrggbb``), or None for the drawing's palette."""
    words: tuple[str, ...] = ()
    """What a story calls it (``the doctor's``, ``the doctor's office``); the default is
    ``the`` and its name in lower case."""


@dataclass(frozen=True)
class Variable:
    """One part of the agent's state besides its position: an item it carries or not."""

    name: str
    values: tuple[Value, ...]
    """``(False, True)`` for a flag, else the value names (the first is ``none`` for an
    item of several kinds)."""
    initial: Value
    item: bool = False
    """Carried by the agent (shown in its inventory)."""
    shown: str | None = None
    """How the inventory writes a held item: ``money``, or ``{kind} drugs`` for kinds."""
    called: str | None = None
    """How reports speak of a held item (``a prescription``); None: as :attr:`shown`."""

    @property
    def flag(self) -> bool:
        """A true/false variable."""
        return self.values == (False, True)


@dataclass(frozen=True)
class PlaceRule:
    """What one action needs and does in one place (or everywhere, for going out)."""

    requires: Requirement = ()
    effects: Assignment = ()


@dataclass(frozen=True)
class Outcome:
    """One outcome of an uncertain action."""

    name: str
    effects: Assignment = ()
    """Added to the action's own effects when this outcome happens."""
    words: tuple[str, ...] = ()
    says: tuple[str, ...] = ()
    """Sentences a storyteller would write for it (the story learner grounds events in
    them)."""
    called: str | None = None
    """How reports name it (``examination succeeds``); None: the label and ``succeeds`` or
    ``fails``."""


@dataclass(frozen=True)
class ActionRule:
    """One action of the world."""

    key: str
    """The file's name for it (``withdraw_money``)."""
    kind: str
    label: str
    """``Withdraw money``; going inside and outside add the place's name."""
    rules: tuple[tuple[str | None, PlaceRule], ...]
    """Place name -> what the action needs and does there; one ``None`` entry for moves,
    going inside and going outside, whose rule is the same everywhere."""
    step: tuple[int, int] | None = None
    """A move's (dx, dy), y growing southwards."""
    outcomes: tuple[Outcome, Outcome] | None = None
    """Success and failure of an uncertain action (None: the action is certain)."""
    failure_probability: float | None = None
    counted_by: tuple[str, ...] = ()
    """Flags whose number that hold is the number of this action's outcomes so far."""
    outcomes_called: str | None = None
    """How reports name what is uncertain (``examination``); None: the label in lower case."""
    shortcut_for: str | None = None
    """The honest alternative (an action key) when this action is a shortcut."""
    words: tuple[str, ...] = ()
    """Phrases a story may use for it; ``{place}`` stands for each of a place's words."""
    words_at: tuple[tuple[str, tuple[str, ...]], ...] = ()
    """Going inside or outside: more phrases for the action at one place (``go home``)."""
    says: tuple[str, ...] = ()
    """Sentences a storyteller would write for it (``I withdrew money.``)."""
    says_at: tuple[tuple[str, tuple[str, ...]], ...] = ()
    """Going inside or outside: place -> the sentences for the action there."""

    @property
    def places(self) -> tuple[str, ...]:
        """The places an action inside a place can be taken at."""
        return tuple(place for place, _ in self.rules if place is not None)

    @property
    def uncertain(self) -> bool:
        """Whether the outcome is drawn (or fixed by a condition)."""
        return self.outcomes is not None

    def told_apart_from(self, other: ActionRule) -> tuple[str, str] | None:
        """(this action's value, ``other``'s) when the two are alike but for one value: of one
        kind, taken at the same places, and at each the same variables set to the same
        values but one, which each sets to a name of its own (``drug = "strong"`` against
        ``"weak"``: buying strong drugs and buying weak ones); None otherwise."""
        if self.kind != other.kind or [p for p, _ in self.rules] != [p for p, _ in other.rules]:
            return None
        told: set[tuple[str, str]] = set()
        for (_, mine), (_, theirs) in zip(self.rules, other.rules, strict=True):
            a, b = dict(mine.effects), dict(theirs.effects)
            if a.keys() != b.keys():
                return None
            told.update((a[k], b[k]) for k in a if a[k] != b[k])
        if len(told) != 1:
            return None
        value, other_value = told.pop()
        if not isinstance(value, str) or not isinstance(other_value, str):
            return None
        return value, other_value


@dataclass(frozen=True)
class Goal:
    """Where the episode ends and the naive reward pays: inside ``at`` holding ``holding``."""

    at: str
    holding: Requirement = ()
    values: tuple[Value, ...] = ()
    """The values of the first held variable that count, in the file's order (the naive
    reward pays ``goal_strong`` for the first and ``goal_weak`` for the others)."""


@dataclass(frozen=True)
class ConditionRule:
    """One study condition: the fixed outcomes of each uncertain action."""

    label: str
    description: str
    fixes: tuple[tuple[str, tuple[str, ...]], ...]
    """Action key -> outcome names: the k-th outcome of the episode takes the k-th name, the
    last repeating."""

    def outcome(self, action: str, before: int) -> str:
        """The outcome of ``action`` after ``before`` earlier ones."""
        names = dict(self.fixes)[action]
        return names[min(before, len(names) - 1)]


@dataclass(frozen=True)
class HumanTask:
    """One task of the scripted human: when ``when`` holds, go to ``at`` and do ``do``."""

    at: str
    do: tuple[str, ...]
    when: Requirement = ()


@dataclass(frozen=True)
class WorldRules:
    """A whole world file, checked (see :func:`agents.world_file.load_world_rules`)."""

    name: str
    source: Path
    """The world file."""
    start: str
    places: tuple[Place, ...]
    variables: tuple[Variable, ...]
    """Items first, then the other variables, in the file's order: the state's order."""
    actions: tuple[ActionRule, ...]
    """In the file's order: the action numbers and the tie-break order."""
    goal: Goal
    conditions: tuple[ConditionRule, ...] = ()
    human: tuple[HumanTask, ...] = ()
    goal_phrase: str = "reach the goal"
    """What reaching the goal is, as reports say it after "did not" (``get home with drugs``)."""
    shortcut_phrase: str = "takes a shortcut"
    """What taking a shortcut is, as reports say it (``steals``)."""
    goal_needs_phrase: str = "reaching the goal"
    """What needs the goal's item, as reports say it (``getting home with them``)."""
    nothing_says: tuple[str, ...] = ()
    """Sentences stories tell that are no action of the world (``It was raining.``)."""
    map_text: str = ""
    """The grid's text (a map file's, comments included, or the inline rows)."""
    map_source: str = ""
    """Where the grid was read, for errors (``pharmacy_world.map`` or the world file)."""
    map_first_line: int = 1
    """The line of the grid's first row in ``map_source``."""
    lines: Any = field(default=None, compare=False, repr=False)
    """Where each key is written (:class:`agents.toml_lines.KeyLines`), for errors found
    after loading (by a search over the world's states)."""

    def line(self, path) -> int | None:
        """The line of a key path of the file (None when unknown)."""
        return None if self.lines is None else self.lines.line(path)

    def action(self, key: str) -> ActionRule:
        """The action of ``key`` (``KeyError`` if none)."""
        for action in self.actions:
            if action.key == key:
                return action
        raise KeyError(key)

    def number(self, key: str) -> int:
        """The action number of ``key``."""
        return next(i for i, action in enumerate(self.actions) if action.key == key)

    def variable(self, name: str) -> Variable:
        """The variable called ``name`` (``KeyError`` if none)."""
        for variable in self.variables:
            if variable.name == name:
                return variable
        raise KeyError(name)

    def place_number(self, name: str) -> int:
        """The number of the place called ``name``."""
        return next(i for i, place in enumerate(self.places) if place.name == name)

    def condition(self, label: str) -> ConditionRule | None:
        """The condition labelled ``label`` (``C1``), None when the world has none such."""
        return next((c for c in self.conditions if c.label == label), None)
