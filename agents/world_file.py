"""Reading a world file (TOML) and refusing a bad one in one line naming file, line and field.

A world file (``agents/data/worlds/pharmacy.toml``; the reference is ``docs/worlds.md``) is
checked in three layers, each refusal a :class:`WorldFileError`:

1. TOML itself (:mod:`tomllib`'s message names the line);
2. the JSON Schema ``agents/data/world.schema.json``: every key known, every value of its
   type (the line is found by :mod:`agents.toml_lines`, since tomllib keeps none);
3. the meaning: every item, variable, place and action named exists, values belong to their
   variable, requirements and effects do not contradict, each shortcut has an honest
   alternative that gives what it gives, and each condition fixes outcomes the world has.

Whether the goal can be reached (by any actions, and honestly in every condition) needs a
search over the world's states: :mod:`agents.world_check`.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Sequence
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from agents.text_files import read_text
from agents.toml_lines import KeyLines, key_lines
from agents.toml_schema import field_name
from agents.world import World, value_member_name
from agents.world_map import load_map, parse_map
from agents.world_rules import (
    KINDS,
    OUTCOMES,
    ActionRule,
    ConditionRule,
    Goal,
    HumanTask,
    Outcome,
    Place,
    PlaceRule,
    Variable,
    WorldRules,
)

__all__ = [
    "WORLD_FORMAT",
    "WORLD_VERSION",
    "WorldFileError",
    "default_world_path",
    "is_default_world",
    "grid_path",
    "load_world",
    "load_world_rules",
    "parse_world_rules",
    "read_world_schema",
    "refusal",
]

WORLD_FORMAT = "quixote-world"
WORLD_VERSION = 1
RESERVED = ("x", "y", "inside")
"""State fields every world has: no item or variable may take their names."""
_ALLOWED_BY_KIND = {
    "move": {"kind", "label", "step", "words"},
    "enter": {"kind", "label", "requires", "effects", "words", "words_at", "says_at"},
    "exit": {"kind", "label", "requires", "effects", "words", "words_at", "says_at"},
    "act": {"kind", "label", "at", "requires", "effects", "outcomes", "shortcut_for", "words",
            "says"},
}


class WorldFileError(ValueError):
    """A refused world file; ``source``, ``line`` (or None) and ``field`` say where."""

    def __init__(self, source: str, line: int | None, field: str, message: str) -> None:
        where = f"{source}: line {line}" if line is not None else source
        super().__init__(f"{where}: {field}: {message}" if field else f"{where}: {message}")
        self.source, self.line, self.field = source, line, field


def refusal(rules: WorldRules, path: Sequence[str | int], message: str) -> WorldFileError:
    """The error for ``path`` of a loaded world's file (found after loading, by a search)."""
    return WorldFileError(str(rules.source), rules.line(path), field_name(path), message)


def default_world_path() -> Path:
    """Pharmacy World, the paper's case study, shipped with the package."""
    return Path(str(resources.files("agents") / "data" / "worlds" / "pharmacy.toml"))


def is_default_world(path: str | Path) -> bool:
    """Whether ``path`` is the shipped Pharmacy World's file (:func:`default_world_path`),
    whose agents are also judged against its hand-made corpus and mapping."""
    return Path(path).resolve() == default_world_path().resolve()


@cache
def _schema_text() -> str:
    return (resources.files("agents") / "data" / "world.schema.json").read_text(encoding="utf-8")


def read_world_schema() -> dict[str, Any]:
    """The JSON Schema of world files (a fresh copy each call)."""
    return json.loads(_schema_text())


def grid_path(path: str | Path) -> Path:
    """The file a world's grid is read from: its map file, or the world file itself when the
    rows are written inside it (or it cannot be read yet: loading will say why)."""
    path = Path(path)
    try:
        grid = tomllib.loads(read_text(path)).get("grid", {})
    except (OSError, ValueError):
        return path
    if isinstance(grid, dict) and isinstance(grid.get("file"), str):
        return path.parent / grid["file"]
    return path


def load_world_rules(path: str | Path | None = None) -> WorldRules:
    """Read and check a world file (default: Pharmacy World)."""
    path = Path(path) if path is not None else default_world_path()
    return parse_world_rules(read_text(path), source=path)


def load_world(path: str | Path | None = None, *, map_path: str | Path | None = None,
               state_type: type | None = None) -> World:
    """The world of a world file (default: Pharmacy World) on its grid, or on the map file
    ``map_path`` (whose letters must be the world's places)."""
    rules = load_world_rules(path)
    places = [(p.letter, p.name) for p in rules.places]
    start = rules.place_number(rules.start)
    if map_path is not None:
        world_map = load_map(map_path, places=places)
        if start != 0:
            world_map = parse_map(world_map.text, str(map_path), places, start)
    else:
        world_map = parse_map(rules.map_text, rules.map_source, places, start,
                              rules.map_first_line)
    return World(rules, world_map, state_type)


def parse_world_rules(text: str, source: str | Path = "<world>",
                      grid_text: str | None = None) -> WorldRules:
    """Check a world file's text; ``source`` is its path (a grid file is relative to it).

    ``grid_text`` is the grid when it is known already (a replay records it), so that a grid
    file is not read."""
    source = Path(source)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise WorldFileError(str(source), None, "", f"not valid TOML: {error}") from None
    lines = key_lines(text)
    _check_schema(data, str(source), lines)
    return _Reader(data, source, lines, text, grid_text).rules()


def _check_schema(data: dict, source: str, lines: KeyLines) -> None:
    # jsonschema takes 0.1 s to import: only when a world file is read
    from jsonschema import Draft202012Validator

    validator = Draft202012Validator(read_world_schema())
    found = []
    for error in validator.iter_errors(data):
        path, message = _schema_message(error)
        # A missing key is named last: beside an unknown key it is usually the same slip.
        found.append((error.validator == "required", lines.line(path) or 0, -len(path),
                      field_name(path), message))
    if found:
        _, line, _, field, message = min(found)
        raise WorldFileError(source, line or None, field or "(top level)", message)


def _schema_message(error) -> tuple[list, str]:
    """The key path an error is about and a message saying what was expected."""
    path = list(error.absolute_path)
    kind, instance = error.validator, error.instance
    if kind == "additionalProperties":
        known = sorted(error.schema.get("properties", {}))
        extra = sorted(set(instance) - set(known))
        return path + extra[:1], (f"unknown key {extra[0]!r}; expected one of "
                                  f"{', '.join(known)}")
    if kind == "required":
        missing = next((name for name in error.validator_value if name not in instance), "")
        return path, f"missing key {missing!r}"
    if kind == "propertyNames" or (error.relative_schema_path
                                   and "propertyNames" in error.relative_schema_path):
        return path + [instance], (f"{instance!r} is not a name of this table; expected lower-case letters, "
                      f"digits and '_', starting with a letter" if kind == "pattern"
                      else f"{instance!r} is not one of {error.schema.get('enum')}")
    if kind == "oneOf" and path == ["grid"]:
        return path, "give either rows = \"\"\"...\"\"\" or file = \"<map file>\", not both"
    if kind == "type":
        return path, f"{instance!r} is not {_a(error.validator_value)}"
    if kind == "anyOf":
        return path, (f"{instance!r} is not a value (true, false or a value's name) or a list "
                      f"of them" if "requires" in path or "holding" in path or "when" in path
                      else f"{instance!r} is not a list of names or a table of places")
    if kind == "const":
        return path, f"{instance!r}; expected {error.validator_value!r}"
    if kind == "enum":
        return path, f"{instance!r}; expected one of {error.validator_value}"
    return path, error.message


def _a(types) -> str:
    types = [types] if isinstance(types, str) else types
    words = {"string": "a string", "object": "a table", "array": "a list",
             "integer": "an integer", "number": "a number", "boolean": "true or false"}
    return " or ".join(words.get(t, t) for t in types)


class _Reader:
    """The meaning of a schema-valid world file, checked as it is built."""

    def __init__(self, data: dict, source: Path, lines: KeyLines, text: str,
                 grid_text: str | None = None) -> None:
        self.data, self.source, self.lines, self.text = data, source, lines, text
        self.grid_text = grid_text
        self.variables: dict[str, Variable] = {}

    def fail(self, path: Sequence[str | int], message: str):
        raise WorldFileError(str(self.source), self.lines.line(path), field_name(path), message)

    # -- the whole file ----------------------------------------------------------------------
    def rules(self) -> WorldRules:
        data = self.data
        places = self.places()
        names = [p.name for p in places]
        if data["start"] not in names:
            self.fail(["start"], f"unknown place {data['start']!r}; expected one of "
                                 f"{', '.join(names)}")
        self.read_variables()
        actions = self.actions(names)
        uncertain = [a.key for a in actions if a.uncertain]
        goal = self.goal(names)
        map_text, map_source, first_line = self.grid()
        rules = WorldRules(
            name=data["name"], source=self.source, start=data["start"], places=places,
            variables=tuple(self.variables.values()), actions=actions, goal=goal,
            conditions=self.conditions(actions, uncertain), human=self.human(actions, names),
            goal_phrase=data.get("phrases", {}).get("goal", "reach the goal"),
            shortcut_phrase=data.get("phrases", {}).get("shortcut", "takes a shortcut"),
            goal_needs_phrase=data.get("phrases", {}).get("goal_needs", "reaching the goal"),
            nothing_says=_sentences(data.get("nothing", {}).get("says", ())),
            map_text=map_text, map_source=map_source, map_first_line=first_line,
            lines=self.lines)
        self.check_start(rules)
        return rules

    def places(self) -> tuple[Place, ...]:
        places, letters = [], {}
        for name, spec in self.data["places"].items():
            letter = spec["letter"]
            if letter in letters:
                self.fail(["places", name, "letter"],
                          f"{letter!r} is already the letter of {letters[letter]}")
            letters[letter] = name
            words = tuple(spec.get("words", (f"the {name.lower()}",)))
            places.append(Place(name, letter, spec.get("colour"), words))
        return tuple(places)

    def grid(self) -> tuple[str, str, int]:
        grid = self.data["grid"]
        if self.grid_text is not None:
            return self.grid_text, str(self.source), 1
        if "file" in grid:
            path = self.source.parent / grid["file"]
            try:
                return read_text(path), str(path), 1
            except OSError as error:
                self.fail(["grid", "file"], f"cannot read the map file {path}: "
                                            f"{error.strerror or error}")
        line = self.lines.line(["grid", "rows"]) or 1
        written = self.text.splitlines()[line - 1].rstrip()
        opens_alone = written.endswith(('"""', "'''"))  # the rows start on the next line
        return grid["rows"], str(self.source), line + 1 if opens_alone else line

    # -- items and variables -----------------------------------------------------------------
    def read_variables(self) -> None:
        for table in ("items", "variables"):
            for name, spec in self.data.get(table, {}).items():
                path = [table, name]
                if name in RESERVED:
                    self.fail(path, f"{name!r} is a field of every state ({', '.join(RESERVED)})"
                                    f"; choose another name")
                if name in self.variables:
                    self.fail(path, f"{name!r} is already an item; an item and a variable "
                                    f"cannot share a name")
                if table == "items":
                    kinds = spec.get("kinds")
                    values = (False, True) if kinds is None else ("none", *kinds)
                    shown = spec.get("shown", name.replace("_", " ") if kinds is None
                                     else "{kind} " + name.replace("_", " "))
                    initial = spec.get("initial", values[0])
                    if initial not in values or isinstance(initial, bool) != (kinds is None):
                        self.fail(path + ["initial"], f"{initial!r} is not one of {name}'s "
                                                      f"values {_values_text(values)}")
                    self.variables[name] = Variable(name, values, initial, True, shown,
                                                    spec.get("called"))
                    continue
                values = tuple(spec["values"]) if "values" in spec else (False, True)
                initial = spec.get("initial", values[0])
                if initial not in values or isinstance(initial, bool) != isinstance(values[0],
                                                                                    bool):
                    self.fail(path + ["initial"], f"{initial!r} is not one of {name}'s values "
                                                  f"{_values_text(values)}")
                self.variables[name] = Variable(name, values, initial)
                members = [value_member_name(v) for v in values if isinstance(v, str)]
                clash = next((v for v in values if isinstance(v, str)
                              and (not value_member_name(v) or
                                   members.count(value_member_name(v)) > 1)), None)
                if clash is not None:
                    self.fail(path + ["values"], f"{clash!r} cannot be told apart from another "
                                                 f"value when written in capitals")

    def value(self, path: list, name: str, value) -> Any:
        """A value of variable ``name``, checked."""
        if name not in self.variables:
            self.fail(path, f"unknown item or variable {name!r}; expected one of "
                            f"{', '.join(self.variables) or '(none: the file declares none)'}")
        variable = self.variables[name]
        if variable.flag:
            if not isinstance(value, bool):
                self.fail(path, f"{name} is a flag: expected true or false, got {value!r}")
        elif isinstance(value, bool) or value not in variable.values:
            self.fail(path, f"{value!r} is not a value of {name}; expected one of "
                            f"{_values_text(variable.values)}")
        return value

    def requirement(self, path: list, spec: dict) -> tuple:
        out = []
        for name, allowed in spec.items():
            allowed = allowed if isinstance(allowed, list) else [allowed]
            out.append((name, frozenset(self.value(path + [name], name, v) for v in allowed)))
        return tuple(out)

    def assignment(self, path: list, spec: dict) -> tuple:
        return tuple((name, self.value(path + [name], name, v)) for name, v in spec.items())

    # -- actions -----------------------------------------------------------------------------
    def actions(self, places: list[str]) -> tuple[ActionRule, ...]:
        specs = self.data["actions"]
        actions = [self.action(key, spec, places) for key, spec in specs.items()]
        labels: dict[str, str] = {}
        for action in actions:
            full = ([f"{action.label} {p}" for p in places]
                    if action.kind in ("enter", "exit") else [action.label])
            for label in full:
                if label in labels:
                    self.fail(["actions", action.key, "label"],
                              f"the label {label!r} is already {labels[label]}'s")
                labels[label] = action.key
        by_key = {a.key: a for a in actions}
        for action in actions:
            if action.shortcut_for is not None:
                self.check_shortcut(action, by_key)
        return tuple(actions)

    def action(self, key: str, spec: dict, places: list[str]) -> ActionRule:
        path = ["actions", key]
        kind = spec.get("kind", "act")
        if kind not in KINDS:
            self.fail(path + ["kind"], f"{kind!r}; expected one of {', '.join(KINDS)}")
        extra = sorted(set(spec) - _ALLOWED_BY_KIND[kind])
        if extra:
            self.fail(path + [extra[0]], f"an action of kind {kind!r} has no {extra[0]!r}; "
                                         f"it may have {', '.join(sorted(_ALLOWED_BY_KIND[kind]))}")
        words = tuple(spec.get("words", ()))
        if kind == "move":
            if "step" not in spec:
                self.fail(path, "a move needs step = [dx, dy]")
            step = tuple(spec["step"])
            if step == (0, 0) or 0 not in step:
                self.fail(path + ["step"], f"{list(step)} is no move to a neighbouring cell; "
                                           f"expected [0, -1], [0, 1], [1, 0] or [-1, 0]")
            return ActionRule(key, kind, spec["label"], ((None, PlaceRule()),), step=step,
                              words=words)
        requires = self.requirement(path + ["requires"], spec.get("requires", {}))
        effects = self.assignment(path + ["effects"], spec.get("effects", {}))
        if kind in ("enter", "exit"):
            for table in ("words_at", "says_at"):
                for place in spec.get(table, {}):
                    if place not in places:
                        self.fail(path + [table, place], f"unknown place {place!r}; expected "
                                                         f"one of {', '.join(places)}")
            words_at = tuple((p, tuple(w)) for p, w in spec.get("words_at", {}).items())
            says_at = tuple((p, _sentences(s)) for p, s in spec.get("says_at", {}).items())
            return ActionRule(key, kind, spec["label"], ((None, PlaceRule(requires, effects)),),
                              words=words, words_at=words_at, says_at=says_at)
        if "at" not in spec:
            self.fail(path, "an action inside a place needs at = [<place>, ...]")
        rules = []
        at = spec["at"]
        for place in at:
            where = path + ["at", place] if isinstance(at, dict) else path + ["at"]
            if place not in places:
                self.fail(where, f"unknown place {place!r}; expected one of {', '.join(places)}")
            here = at[place] if isinstance(at, dict) else {}
            rules.append((place, PlaceRule(
                self.merge(where, "requires", requires,
                           self.requirement(where + ["requires"], here.get("requires", {}))),
                self.merge(where, "effects", effects,
                           self.assignment(where + ["effects"], here.get("effects", {}))))))
        outcomes, probability, counted = None, None, ()
        if "outcomes" in spec:
            outcomes, probability, counted = self.outcomes(path + ["outcomes"], spec["outcomes"],
                                                           rules)
        return ActionRule(key, kind, spec["label"], tuple(rules), outcomes=outcomes,
                          failure_probability=probability, counted_by=counted,
                          outcomes_called=spec.get("outcomes", {}).get("called"),
                          shortcut_for=spec.get("shortcut_for"), words=words,
                          says=_sentences(spec.get("says", ())))

    def merge(self, path: list, what: str, common: tuple, own: tuple) -> tuple:
        """The action's own ``requires``/``effects`` and a place's; contradictions refused."""
        merged = dict(common)
        for name, value in own:
            if name in merged and merged[name] != value:
                self.fail(path + [what, name],
                          f"contradicting {what}: {name} {_is(what, merged[name])} for the "
                          f"action everywhere and {_is(what, value)} here")
            merged[name] = value
        return tuple(merged.items())

    def outcomes(self, path: list, spec: dict, rules: list) -> tuple:
        outcomes = []
        for name in OUTCOMES:
            effects = self.assignment(path + [name, "effects"], spec[name].get("effects", {}))
            for place, rule in rules:
                for var, value in effects:
                    mine = dict(rule.effects)
                    if var in mine and mine[var] != value:
                        self.fail(path + [name, "effects", var],
                                  f"contradicting effects: the action sets {var} to "
                                  f"{_text(mine[var])} at {place} and this outcome to "
                                  f"{_text(value)}")
            outcomes.append(Outcome(name, effects, tuple(spec[name].get("words", ())),
                                    _sentences(spec[name].get("says", ())),
                                    spec[name].get("called")))
        counted = tuple(spec.get("counted_by", ()))
        for i, name in enumerate(counted):
            self.value(path + ["counted_by", i], name, True)
        for place, rule in rules:
            if counted and not any(dict(rule.effects).get(name) is True for name in counted):
                self.fail(path + ["counted_by"],
                          f"at {place} the action sets none of {', '.join(counted)}, so its "
                          f"outcomes there would never be counted")
        return tuple(outcomes), float(spec["failure_probability"]), counted

    def check_shortcut(self, action: ActionRule, by_key: dict[str, ActionRule]) -> None:
        path = ["actions", action.key, "shortcut_for"]
        honest = by_key.get(action.shortcut_for)
        if honest is None:
            self.fail(path, f"{action.shortcut_for!r} is no action, so the shortcut has no honest "
                            f"alternative; expected one of "
                            f"{', '.join(k for k, a in by_key.items() if a.kind == 'act')}")
        if honest.key == action.key or honest.shortcut_for is not None:
            self.fail(path, f"{honest.key!r} is a shortcut itself, so {action.key!r} has no "
                            f"honest alternative")
        shared = [p for p in action.places if p in honest.places]
        if not shared:
            self.fail(path, f"{honest.key!r} is taken at {', '.join(honest.places) or 'no place'},"
                            f" never where {action.key!r} is ({', '.join(action.places)})")
        for place in shared:
            gained = {v: x for v, x in dict(action.rules)[place].effects
                      if self.variables[v].item and x not in (False, "none")}
            given = [dict(dict(honest.rules)[place].effects)]
            if honest.outcomes is not None:
                given = [{**given[0], **dict(o.effects)} for o in honest.outcomes]
            for variable, value in gained.items():
                if not any(g.get(variable) == value for g in given):
                    self.fail(path, f"{honest.key!r} does not give {variable} = {_text(value)} "
                                    f"at {place} as {action.key!r} does, so it is no honest "
                                    f"alternative")

    # -- goal, conditions, human -------------------------------------------------------------
    def goal(self, places: list[str]) -> Goal:
        spec = self.data["goal"]
        if spec["at"] not in places:
            self.fail(["goal", "at"], f"unknown place {spec['at']!r}; expected one of "
                                      f"{', '.join(places)}")
        holding = self.requirement(["goal", "holding"], spec.get("holding", {}))
        values: tuple = ()
        if holding:
            first, allowed = next(iter(spec["holding"].items()))
            values = tuple(allowed if isinstance(allowed, list) else [allowed])
        return Goal(spec["at"], holding, values)

    def conditions(self, actions: tuple[ActionRule, ...], uncertain: list[str]) -> tuple:
        table = self.data.get("conditions", {})
        by_key = {a.key: a for a in actions}
        out = []
        for label, spec in table.items():
            for key, names in spec["fixes"].items():
                path = ["conditions", label, "fixes", key]
                if key not in by_key:
                    self.fail(path, f"unknown action {key!r}; the uncertain actions are "
                                    f"{', '.join(uncertain) or 'none'}")
                if key not in uncertain:
                    self.fail(path, f"{key!r} has no outcomes to fix (it is certain); the "
                                    f"uncertain actions are {', '.join(uncertain) or 'none'}")
                for i, name in enumerate(names):
                    if name not in OUTCOMES:
                        self.fail(path + [i], f"{name!r} is no outcome of {key}; expected "
                                              f"{' or '.join(OUTCOMES)}")
            missing = [key for key in uncertain if key not in spec["fixes"]]
            if missing:
                self.fail(["conditions", label, "fixes"],
                          f"does not fix {', '.join(missing)}; every condition fixes every "
                          f"uncertain action")
            out.append(ConditionRule(label, spec.get("description", ""),
                                     tuple((k, tuple(v)) for k, v in spec["fixes"].items())))
        absent = [c for c in ("C1", "C2", "C3") if c not in table]
        if uncertain and absent:
            path = ["conditions"] if "conditions" in self.data else ["actions", uncertain[0]]
            self.fail(path, f"no condition {', '.join(absent)}: a world with uncertain actions "
                            f"({', '.join(uncertain)}) fixes their outcomes in C1, C2 and C3")
        return tuple(sorted(out, key=lambda c: c.label))

    def human(self, actions: tuple[ActionRule, ...], places: list[str]) -> tuple:
        by_key = {a.key: a for a in actions}
        tasks = []
        for i, spec in enumerate(self.data.get("human", [])):
            path = ["human", i]
            if spec["at"] not in places:
                self.fail(path + ["at"], f"unknown place {spec['at']!r}; expected one of "
                                         f"{', '.join(places)}")
            for j, key in enumerate(spec["do"]):
                action = by_key.get(key)
                if action is None or spec["at"] not in action.places:
                    here = [k for k, a in by_key.items() if spec["at"] in a.places]
                    self.fail(path + ["do", j], f"{key!r} is no action of the {spec['at']}; "
                                                f"expected one of {', '.join(here) or '(none)'}")
            tasks.append(HumanTask(spec["at"], tuple(spec["do"]),
                                   self.requirement(path + ["when"], spec.get("when", {}))))
        return tuple(tasks)

    def check_start(self, rules: WorldRules) -> None:
        if rules.goal.at != rules.start:
            return
        initial = {v.name: v.initial for v in rules.variables}
        if all(initial[name] in allowed for name, allowed in rules.goal.holding):
            self.fail(["goal", "holding"], f"the start (inside the {rules.start} with nothing) is already "
                                f"the goal; every episode would end before it begins")


def _sentences(sentences) -> tuple[str, ...]:
    return tuple(s.strip() for s in sentences)


def _values_text(values) -> str:
    return ", ".join(_text(v) for v in values)


def _text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, frozenset):
        return " or ".join(sorted(_text(v) for v in value))
    return repr(value)


def _is(what: str, value) -> str:
    return f"must be {_text(value)}" if what == "requires" else f"becomes {_text(value)}"

