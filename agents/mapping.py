"""The correspondence between story events and what happens in Pharmacy World.

What the world can report is a *trigger*: an action taken at a place (``Get examined`` in the
Clinic, ``Go inside Bank`` from the Bank's cell) or an examination's outcome. An
:class:`EventMapping` says which triggers each story event corresponds to, each with a weight
(1 for the hand-made mapping; a match's confidence for the robustness experiments' matcher).

File format: ``agents/data/event_actions.toml``, read by :func:`load_mapping` and written by
:func:`mapping_toml`. Two additions serve mappings proposed by a
matcher (``quixote stories learn`` writes them): an event may map to several actions, as an
array of tables (``"buy medicine" = [{ action = "Purchase strong drugs" }, { action = "Pick up
strong drugs" }]``), each table may carry ``weight`` and ``similarity`` (default 1); and a
``[removed]`` table lists ``events`` that correspond to no action: they are corpus vocabulary
but removed from the tree (paper 6.1).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import tomlkit

from agents.rules import MOVE_ACTIONS, Action, action_label, actions_at
from agents.text_files import read_text
from agents.world_map import Building

__all__ = [
    "EventMapping",
    "Trigger",
    "OUTCOME_SUCCESS",
    "OUTCOME_FAILURE",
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


def action_trigger(action: Action | int, place: Building | int | None) -> int:
    """The trigger number of ``action`` taken at ``place`` (``None`` or -1: outside)."""
    place = -1 if place is None else int(place)
    return int(action) * _PLACES + place + 1


def trigger_name(trigger: int) -> str:
    """A readable name: ``Go inside Bank``, ``Get examined @ Clinic``, ``examination succeeds``."""
    if trigger == OUTCOME_SUCCESS:
        return "examination succeeds"
    if trigger == OUTCOME_FAILURE:
        return "examination fails"
    action, place = divmod(trigger, _PLACES)
    building = None if place == 0 else Building(place - 1)
    label = action_label(action, building)
    if building is not None and Action(action) not in (Action.GO_INSIDE, Action.GO_OUTSIDE):
        label += f" @ {building.title}"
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


def _all_labels() -> dict[str, list[int]]:
    """Every action label -> the triggers that carry it (moves included)."""
    labels: dict[str, list[int]] = {}
    for building in [None, *Building]:
        for action in actions_at(building):
            if action == Action.GO_INSIDE:
                for target in Building:
                    labels.setdefault(action_label(action, target), []).append(
                        action_trigger(action, target))
            else:
                labels.setdefault(action_label(action, building), []).append(
                    action_trigger(action, building))
    return labels


def parse_action_label(label: str, at: list[str] | None = None) -> list[int]:
    """The triggers of an action label (restricted to the buildings ``at``), else ValueError."""
    labels = _all_labels()
    if label not in labels:
        raise ValueError(f"unknown action label {label!r}; expected one of {sorted(labels)}")
    triggers = labels[label]
    if at is None:
        return triggers
    titles = {b.title: b for b in Building}
    chosen = []
    for name in at:
        if name not in titles:
            raise ValueError(f"unknown building {name!r}; expected one of {sorted(titles)}")
        trigger = action_trigger(parse_action_label_action(label), titles[name])
        if trigger not in triggers:
            raise ValueError(f"action {label!r} does not exist in the {name}")
        chosen.append(trigger)
    return chosen


def parse_action_label_action(label: str) -> Action:
    """The :class:`Action` behind a label (``Go inside Bank`` -> ``GO_INSIDE``)."""
    for action in Action:
        if label == action_label(action) or label.startswith(action_label(action) + " "):
            return action
    raise ValueError(f"unknown action label {label!r}")


@dataclass(frozen=True)
class EventMapping:
    """Story event -> the triggers it corresponds to."""

    triggers: dict[str, tuple[Trigger, ...]]
    removed: tuple[str, ...] = ()
    """Events of the corpus that correspond to no action: removed from the tree (paper 6.1)."""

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
            action, place = divmod(t.trigger, _PLACES)
            if t.trigger < OUTCOME_SUCCESS and action == Action.GO_INSIDE and place > 0:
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
        here = tuple(t for t in triggers
                     if t.trigger >= OUTCOME_SUCCESS or t.trigger % _PLACES in (0, building + 1))
        placed = {t.trigger % _PLACES for t in triggers if t.trigger < OUTCOME_SUCCESS}
        return here if here and len(placed) > 1 else triggers

    def events_of_trigger(self, trigger: int) -> tuple[str, ...]:
        """The events a trigger corresponds to (the translation used for acceptability)."""
        return tuple(e for e, ts in self.triggers.items() if any(t.trigger == trigger for t in ts))


def default_mapping_path() -> Path:
    """The hand-made mapping, shipped with the package."""
    return Path(str(resources.files("agents") / "data" / "event_actions.toml"))


def load_mapping(path: str | Path | None = None) -> EventMapping:
    """Read and validate a mapping file against the world's actions."""
    path = Path(path) if path is not None else default_mapping_path()
    try:
        data = tomllib.loads(read_text(path))
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: not valid TOML: {error}") from None
    events = data.get("events")
    if not isinstance(events, dict) or not events:
        raise ValueError(f"{path}: expected an [events] table mapping each event")
    triggers: dict[str, tuple[Trigger, ...]] = {}
    for event, spec in events.items():
        where = f"{path}: events.{event!r}"
        specs = spec if isinstance(spec, list) and spec else [spec]
        found: list[Trigger] = []
        for one in specs:
            found += _parse_event_spec(one, where)
        triggers[event] = tuple(found)
    table = data.get("removed", {})
    removed = table.get("events", []) if isinstance(table, dict) else table
    if not isinstance(removed, list) or not all(isinstance(e, str) for e in removed):
        raise ValueError(f"{path}: removed.events must be a list of event names, got {removed!r}")
    both = sorted(set(removed) & set(triggers))
    if both:
        raise ValueError(f"{path}: event(s) {both} are both mapped and removed")
    return EventMapping(triggers, tuple(removed))


def _parse_event_spec(spec, where: str) -> list[Trigger]:
    """The triggers of one ``{ action = ..., at = ..., weight = ..., similarity = ... }`` or
    ``{ outcome = ... }`` table."""
    if not isinstance(spec, dict) or ("action" in spec) == ("outcome" in spec):
        raise ValueError(f"{where}: give exactly one of action = \"<label>\" or "
                         f"outcome = \"success\"|\"failure\", got {spec!r}")
    numbers = {}
    for key in ("weight", "similarity"):
        value = spec.get(key, 1.0)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{where}: {key} must be a number, got {value!r}")
        numbers[key] = float(value)
    if "outcome" in spec:
        outcome = spec["outcome"]
        if outcome not in ("success", "failure"):
            raise ValueError(f"{where}: outcome {outcome!r}; expected 'success' or 'failure'")
        found = [OUTCOME_SUCCESS if outcome == "success" else OUTCOME_FAILURE]
    else:
        try:
            found = parse_action_label(spec["action"], spec.get("at"))
        except ValueError as error:
            raise ValueError(f"{where}: {error}") from None
        if any(divmod(t, _PLACES)[0] in MOVE_ACTIONS for t in found):
            raise ValueError(f"{where}: moves are no story events, got {spec['action']!r}")
    return [Trigger(t, numbers["weight"], numbers["similarity"]) for t in found]


def _trigger_table(trigger: Trigger) -> tomlkit.items.InlineTable:
    """One trigger as the file writes it: ``{ action = ..., at = [...], weight, similarity }``
    or ``{ outcome = ..., weight, similarity }``."""
    table = tomlkit.inline_table()
    if trigger.trigger in (OUTCOME_SUCCESS, OUTCOME_FAILURE):
        table["outcome"] = "success" if trigger.trigger == OUTCOME_SUCCESS else "failure"
    else:
        action, place = divmod(trigger.trigger, _PLACES)
        building = Building(place - 1) if place else None
        if Action(action) in (Action.GO_INSIDE, Action.GO_OUTSIDE) or building is None:
            table["action"] = action_label(action, building)
        else:
            table["action"] = action_label(action)
            table["at"] = [building.title]
    table["weight"] = float(trigger.weight)
    table["similarity"] = float(trigger.similarity)
    return table


def mapping_toml(mapping: EventMapping, header: Sequence[str] = (),
                 comments: Mapping[str, str] | None = None) -> str:
    """``mapping`` as a mapping file (the format :func:`load_mapping` reads, which reads it
    back equal): ``header`` lines as comments on top, and ``comments[event]`` as a comment
    above that event's line."""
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
            events.add(event, _trigger_table(triggers[0]))
        else:
            specs = tomlkit.array()
            specs.multiline(True)
            specs.extend(_trigger_table(t) for t in triggers)
            events.add(event, specs)
    document.add("events", events)
    removed = tomlkit.table()
    removed.add(tomlkit.comment("Events that matched no action: removed from the tree "
                                "(paper 6.1)."))
    removed.add("events", list(mapping.removed))
    document.add("removed", removed)
    return tomlkit.dumps(document)
