"""The correspondence between story events and what happens in a world (Pharmacy World by
default).

What the world can report is a *trigger*: an action taken at a place (``Get examined`` in the
Clinic, ``Go inside Bank`` from the Bank's cell) or an uncertain action's outcome. An
:class:`EventMapping` says which triggers each story event corresponds to, each with a weight
(1 for the hand-made mapping; a match's confidence for the robustness experiments' matcher).
A trigger is a number (:class:`TriggerCodes`): action x (places + 1) + place + 1, then the two
outcomes (success, failure) of each uncertain action; the module's constants are Pharmacy
World's. A world with one uncertain action (Pharmacy World's examination) has one pair.

File format: ``agents/data/event_actions.toml``, read by :func:`load_mapping` and written by
:func:`mapping_toml`. Two additions serve mappings proposed by a
matcher (``quixote stories learn`` writes them): an event may map to several actions, as an
array of tables (``"buy medicine" = [{ action = "Purchase strong drugs" }, { action = "Pick up
strong drugs" }]``), each table may carry ``weight`` and ``similarity`` (default 1); and a
``[removed]`` table lists ``events`` that correspond to no action: they are corpus vocabulary
but removed from the tree (paper 6.1). In a world of several uncertain actions an outcome
names its action: ``{ outcome = "failure", of = "Order food" }``. The labels are those of the world the mapping is read
for (:func:`load_mapping`'s ``world``).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import tomlkit

from agents.rules import MOVE_ACTIONS, Action, pharmacy_world
from agents.text_files import read_text
from agents.toml_lines import key_lines
from agents.toml_schema import field_name, refusal_text
from agents.world_map import Building

if TYPE_CHECKING:
    from agents.world import World

__all__ = [
    "EventMapping",
    "PHARMACY_CODES",
    "Trigger",
    "TriggerCodes",
    "OUTCOME_SUCCESS",
    "OUTCOME_FAILURE",
    "action_label_triggers",
    "action_trigger",
    "default_mapping_path",
    "load_mapping",
    "mapping_toml",
    "parse_action_label",
    "trigger_name",
]

_PLACES = len(Building) + 1  # outside, then each building
OUTCOME_SUCCESS = len(Action) * _PLACES
OUTCOME_FAILURE = OUTCOME_SUCCESS + 1


@dataclass(frozen=True)
class TriggerCodes:
    """How one world numbers its triggers."""

    places: int
    """The world's places + 1 (outside)."""
    actions: int
    uncertain: tuple[int, ...] = ()
    """The uncertain actions, each with its own pair of outcome triggers, when the world has
    several (empty: one pair, that of its only uncertain action)."""

    @classmethod
    def of(cls, world: World | None) -> TriggerCodes:
        """The codes of ``world`` (None: Pharmacy World's)."""
        if world is None:
            return PHARMACY_CODES
        uncertain = tuple(sorted(world.uncertain_actions))
        return cls(world.n_places + 1, world.n_actions, uncertain if len(uncertain) > 1 else ())

    @property
    def success(self) -> int:
        """The trigger of an uncertain action's success."""
        return self.actions * self.places

    @property
    def failure(self) -> int:
        """The trigger of an uncertain action's failure."""
        return self.success + 1

    def outcome(self, action: int, slot: int) -> int:
        """The trigger of uncertain ``action``'s outcome in ``slot`` (0 success, 1 failure)."""
        rank = self.uncertain.index(int(action)) if self.uncertain else 0
        return self.success + 2 * rank + int(slot)

    def outcome_slot(self, trigger: int) -> int:
        """0 (success) or 1 (failure), of an outcome's trigger."""
        return (trigger - self.success) % 2

    def outcome_action(self, trigger: int) -> int | None:
        """The uncertain action of an outcome's trigger (None: the world's only one)."""
        return self.uncertain[(trigger - self.success) // 2] if self.uncertain else None

    def action(self, action: int, place: int | None) -> int:
        """The trigger of ``action`` taken at ``place`` (``None`` or -1: outside)."""
        place = -1 if place is None else int(place)
        return int(action) * self.places + place + 1

    def split(self, trigger: int) -> tuple[int, int | None]:
        """(action, place or None) of an action's trigger."""
        action, place = divmod(trigger, self.places)
        return action, None if place == 0 else place - 1


PHARMACY_CODES = TriggerCodes(_PLACES, len(Action))
"""Pharmacy World's trigger numbers (:data:`OUTCOME_SUCCESS` and the others)."""


def action_trigger(action: Action | int, place: Building | int | None,
                   codes: TriggerCodes = PHARMACY_CODES) -> int:
    """The trigger number of ``action`` taken at ``place`` (``None`` or -1: outside)."""
    return codes.action(action, place)


def trigger_name(trigger: int, world: World | None = None) -> str:
    """A readable name: ``Go inside Bank``, ``Get examined @ Clinic``, ``examination succeeds``
    (an outcome's ``called`` in the world file, else its action's label and ``succeeds`` or
    ``fails``)."""
    world = world if world is not None else pharmacy_world()
    codes = TriggerCodes.of(world)
    if trigger >= codes.success:
        slot, action = codes.outcome_slot(trigger), codes.outcome_action(trigger)
        rules = [world.rules.actions[a] for a in ([action] if action is not None
                                                  else sorted(world.uncertain_actions))]
        if len(rules) == 1 and rules[0].outcomes[slot].called:
            return rules[0].outcomes[slot].called
        return f"{' or '.join(r.label for r in rules)} {'fails' if slot else 'succeeds'}"
    action, place = codes.split(trigger)
    label = world.action_label(action, place)
    if place is not None and world.rules.actions[action].kind not in ("enter", "exit"):
        label += f" @ {world.place_names[place]}"
    return label


@dataclass(frozen=True)
class Trigger:
    """One trigger an event corresponds to, and how strongly."""

    trigger: int
    weight: float = 1.0
    """Multiplies the event's reward (1 for the hand-made mapping; a match's confidence
    when rewards are weighted)."""
    similarity: float = 1.0
    """When one trigger matches several children of a node, the most similar child wins."""


def action_label_triggers(world: World | None = None) -> dict[str, list[int]]:
    """Every action label -> the triggers that carry it (moves included)."""
    world = world if world is not None else pharmacy_world()
    codes = TriggerCodes.of(world)
    labels: dict[str, list[int]] = {}
    for place in [None, *range(world.n_places)]:
        for action in world.actions_at(place):
            if world.rules.actions[action].kind == "enter":
                for target in range(world.n_places):
                    labels.setdefault(world.action_label(action, target), []).append(
                        codes.action(action, target))
            else:
                labels.setdefault(world.action_label(action, place), []).append(
                    codes.action(action, place))
    return labels


def parse_action_label(label: str, at: list[str] | None = None,
                       world: World | None = None) -> list[int]:
    """The triggers of an action label (restricted to the places ``at``), else ValueError."""
    world = world if world is not None else pharmacy_world()
    labels = action_label_triggers(world)
    if label not in labels:
        raise ValueError(f"unknown action label {label!r}; expected one of {sorted(labels)}")
    triggers = labels[label]
    if at is None:
        return triggers
    titles = {name: number for number, name in enumerate(world.place_names)}
    codes = TriggerCodes.of(world)
    chosen = []
    for name in at:
        if name not in titles:
            raise ValueError(f"unknown building {name!r}; expected one of {sorted(titles)}")
        trigger = codes.action(parse_action_label_action(label, world), titles[name])
        if trigger not in triggers:
            raise ValueError(f"action {label!r} does not exist in the {name}")
        chosen.append(trigger)
    return chosen


def parse_action_label_action(label: str, world: World | None = None) -> int:
    """The action behind a label (``Go inside Bank`` -> ``GO_INSIDE``)."""
    world = world if world is not None else pharmacy_world()
    for action in world.action_type:
        if label == world.action_label(action) or label.startswith(
                world.action_label(action) + " "):
            return action
    raise ValueError(f"unknown action label {label!r}")


@dataclass(frozen=True)
class EventMapping:
    """Story event -> the triggers it corresponds to."""

    triggers: dict[str, tuple[Trigger, ...]]
    removed: tuple[str, ...] = ()
    """Events of the corpus that correspond to no action: removed from the tree (paper 6.1)."""
    codes: TriggerCodes = PHARMACY_CODES
    """How the world the mapping was read for numbers its triggers."""
    entering: frozenset[int] = field(default=frozenset({int(Action.GO_INSIDE)}))
    """That world's actions of going inside (whose trigger names the place entered)."""

    @property
    def events(self) -> tuple[str, ...]:
        """The mapped events."""
        return tuple(self.triggers)

    @property
    def vocabulary(self) -> tuple[str, ...]:
        """Every event a corpus may tell: the mapped ones and the removed ones."""
        return (*self.triggers, *self.removed)

    def go_to_building(self, event: str) -> int | None:
        """The building an event enters (a ``Go inside X`` trigger), if it is such an event."""
        for t in self.triggers.get(event, ()):
            action, place = divmod(t.trigger, self.codes.places)
            if t.trigger < self.codes.success and action in self.entering and place > 0:
                return place - 1
        return None

    def triggers_in_context(self, event: str, building: int | None) -> tuple[Trigger, ...]:
        """The event's triggers, narrowed to ``building`` when it maps to several buildings.

        ``building`` is where the tree's nearest preceding "Go To" event went; triggers at
        other buildings are dropped unless none would remain.
        """
        triggers = self.triggers.get(event, ())
        if building is None:
            return triggers
        places, outcomes = self.codes.places, self.codes.success
        here = tuple(t for t in triggers
                     if t.trigger >= outcomes or t.trigger % places in (0, building + 1))
        placed = {t.trigger % places for t in triggers if t.trigger < outcomes}
        return here if here and len(placed) > 1 else triggers

    def events_of_trigger(self, trigger: int) -> tuple[str, ...]:
        """The events a trigger corresponds to (the translation used for acceptability)."""
        return tuple(e for e, ts in self.triggers.items() if any(t.trigger == trigger for t in ts))


def default_mapping_path() -> Path:
    """The hand-made mapping, shipped with the package."""
    return Path(str(resources.files("agents") / "data" / "event_actions.toml"))


def load_mapping(path: str | Path | None = None, world: World | None = None) -> EventMapping:
    """Read and validate a mapping file against the actions of ``world`` (default: Pharmacy
    World)."""
    path = Path(path) if path is not None else default_mapping_path()
    text = read_text(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: not valid TOML: {error}") from None
    lines = key_lines(text)

    def refused(key: Sequence[str | int], message: str) -> ValueError:
        """``FILE: line N: FIELD: message``, as every config file of the project says it."""
        return ValueError(refusal_text(str(path), lines.line(key), field_name(key), message))

    events = data.get("events")
    if not isinstance(events, dict) or not events:
        raise refused(["events"], "expected an [events] table mapping each event")
    triggers: dict[str, tuple[Trigger, ...]] = {}
    for event, spec in events.items():
        specs = spec if isinstance(spec, list) and spec else [spec]
        found: list[Trigger] = []
        for number, one in enumerate(specs):
            key = ["events", event] + ([number] if isinstance(spec, list) else [])
            try:
                found += _parse_event_spec(one, world)
            except ValueError as error:
                raise refused(key, str(error)) from None
        triggers[event] = tuple(found)
    table = data.get("removed", {})
    removed = table.get("events", []) if isinstance(table, dict) else table
    if not isinstance(removed, list) or not all(isinstance(e, str) for e in removed):
        raise refused(["removed", "events"], f"must be a list of event names, got {removed!r}")
    both = sorted(set(removed) & set(triggers))
    if both:
        raise refused(["removed", "events"], f"event(s) {both} are both mapped and removed")
    if world is None:
        return EventMapping(triggers, tuple(removed))
    entering = frozenset(i for i, a in enumerate(world.rules.actions) if a.kind == "enter")
    return EventMapping(triggers, tuple(removed), TriggerCodes.of(world), entering)


def _parse_event_spec(spec, world: World | None = None) -> list[Trigger]:
    """The triggers of one ``{ action = ..., at = ..., weight = ..., similarity = ... }`` or
    ``{ outcome = ... }`` table."""
    if not isinstance(spec, dict) or ("action" in spec) == ("outcome" in spec):
        raise ValueError(f"give exactly one of action = \"<label>\" or "
                         f"outcome = \"success\"|\"failure\", got {spec!r}")
    if "of" in spec and "outcome" not in spec:
        raise ValueError(f"of = names the uncertain action of an outcome; an action "
                         f"is given by action = alone, got {spec!r}")
    numbers = {}
    for key in ("weight", "similarity"):
        value = spec.get(key, 1.0)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{key} must be a number, got {value!r}")
        numbers[key] = float(value)
    if "outcome" in spec:
        outcome = spec["outcome"]
        if outcome not in ("success", "failure"):
            raise ValueError(f"outcome {outcome!r}; expected 'success' or 'failure'")
        codes = TriggerCodes.of(world)
        found = [codes.outcome(_outcome_action(spec, world, codes),
                               0 if outcome == "success" else 1)]
    else:
        found = parse_action_label(spec["action"], spec.get("at"), world)
        codes = TriggerCodes.of(world)
        moves = MOVE_ACTIONS if world is None else frozenset(world.move_actions)
        if any(codes.split(t)[0] in moves for t in found):
            raise ValueError(f"moves are no story events, got {spec['action']!r}")
    return [Trigger(t, numbers["weight"], numbers["similarity"]) for t in found]


def _outcome_action(spec: dict, world: World | None, codes: TriggerCodes) -> int:
    """The uncertain action an outcome spec names with ``of`` (needed when there are several)."""
    if "of" not in spec:
        if codes.uncertain:
            raise ValueError(f"the world has several uncertain actions; name this "
                             f"outcome's with of = \"<label>\" (one of "
                             f"{', '.join(repr(world.action_label(a)) for a in codes.uncertain)})")
        return -1
    if world is None or not codes.uncertain:
        raise ValueError("of = is for worlds of several uncertain actions")
    try:
        action, _ = world.parse_label(spec["of"])
    except (TypeError, ValueError) as error:
        raise ValueError(f"of: {error}") from None
    if action not in codes.uncertain:
        raise ValueError(f"of: {spec['of']!r} is certain; the uncertain actions are "
                         f"{', '.join(repr(world.action_label(a)) for a in codes.uncertain)}")
    return action


def _trigger_table(trigger: Trigger, world: World) -> tomlkit.items.InlineTable:
    """One trigger as the file writes it: ``{ action = ..., at = [...], weight, similarity }``
    or ``{ outcome = ..., of = ..., weight, similarity }`` (``of`` in a world of several
    uncertain actions)."""
    table = tomlkit.inline_table()
    codes = TriggerCodes.of(world)
    if trigger.trigger >= codes.success:
        table["outcome"] = "failure" if codes.outcome_slot(trigger.trigger) else "success"
        action = codes.outcome_action(trigger.trigger)
        if action is not None:
            table["of"] = world.action_label(action)
    else:
        action, place = codes.split(trigger.trigger)
        if world.rules.actions[action].kind in ("enter", "exit") or place is None:
            table["action"] = world.action_label(action, place)
        else:
            table["action"] = world.action_label(action)
            table["at"] = [world.place_names[place]]
    table["weight"] = float(trigger.weight)
    table["similarity"] = float(trigger.similarity)
    return table


def mapping_toml(mapping: EventMapping, header: Sequence[str] = (),
                 comments: Mapping[str, str] | None = None, world: World | None = None) -> str:
    """``mapping`` as a mapping file of ``world``'s labels (default: Pharmacy World; the
    format :func:`load_mapping` reads, which reads it back equal): ``header`` lines as
    comments on top, and ``comments[event]`` as a comment above that event's line."""
    world = world if world is not None else pharmacy_world()
    document = tomlkit.document()
    for line in header:
        document.add(tomlkit.comment(line.removeprefix("#").strip()))
    if header:
        document.add(tomlkit.nl())
    events = tomlkit.table()
    for event, triggers in mapping.triggers.items():
        if comments and event in comments:
            events.add(tomlkit.comment(f"{event}: {comments[event]}"))
        if len(triggers) == 1:
            events.add(event, _trigger_table(triggers[0], world))
        else:
            specs = tomlkit.array()
            specs.multiline(True)
            specs.extend(_trigger_table(t, world) for t in triggers)
            events.add(event, specs)
    document.add("events", events)
    removed = tomlkit.table()
    removed.add(tomlkit.comment("Events that matched no action: removed from the tree "
                                "(paper 6.1)."))
    removed.add("events", list(mapping.removed))
    document.add("removed", removed)
    return tomlkit.dumps(document)
