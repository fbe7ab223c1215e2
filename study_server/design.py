"""The study design: a TOML file, validated field by field.

The shipped default (``default_study.toml`` beside this module) is the paper's study except
that assignment is ``balanced``. A bad file is refused with one line per bad field, each
``FILE: line N: FIELD: ...`` as a world file's, quoting the bad value and saying what was
expected: the study's own sections are checked against ``design.schema.json``
(:mod:`study_server.design_schema`), each phase's sections by that phase's validators.
"""

from __future__ import annotations

import hashlib
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from agents.toml_lines import KeyLines, key_lines
from agents.world_file import load_world
from analysis.answers_schema import COMPARISON_AGENTS, COMPARISONS, PUBLISHED_AGENT_PATTERN
from study_server.design_schema import read_design_schema, refusal, schema_errors
from study_server.journey_states import PHASES, Validator
from study_server.phases.registry import load_phase

__all__ = [
    "AGENTS",
    "COMPARISON_AGENTS",
    "DEFAULT_DESIGN_NAME",
    "DesignError",
    "PUBLISHED_AGENT_PATTERN",
    "StudyDesign",
    "load_design",
    "parse_design",
]

AGENTS = ("quixote", *COMPARISONS)
"""The study's three agents."""
# COMPARISON_AGENTS and PUBLISHED_AGENT_PATTERN (re-exported here) are defined once, in
# analysis.answers_schema, so that the analysis accepts exactly the agents a design may name;
# ``quixote replays --plays DIR`` makes the human-played agent's replays, and which wb-
# agents exist is the data of the workbench's ``published_agents`` table, checked when the
# server starts.
DEFAULT_DESIGN_NAME = "default_study.toml"
"""The shipped design file, inside this package."""


class DesignError(ValueError):
    """A study design file with one or more bad fields (one line each)."""


@dataclass(frozen=True)
class StudyDesign:
    """A validated study design; field names are ``section.key`` of the TOML file."""

    title: str
    phases: tuple[str, ...]
    """The phases in the order a participant goes through them (``study.phases``)."""
    focal_agent: str
    comparison_agents: tuple[str, ...]
    conditions: tuple[str, ...]
    condition_order: str
    pair_order: str
    assignment: str
    abandon_after_minutes: float
    question: str
    answer_labels: dict[str, str]
    """Button text for ``first``, ``second`` and ``both``."""
    consent_version: str
    consent_text: str
    instructions_text: str
    layout: str
    playback_speed: float
    captions: bool
    rewatch: bool
    step_counter: bool
    """Whether the player shows "Step n of N" (which tells a replay's length)."""
    completion_code: str
    early_code: str
    redirect_url: str
    database_url: str
    replays: str
    world: Path | None
    """The study's world file (``study.world``): its replays are of it and its play phase
    plays it; None: Pharmacy World."""
    sha256: str
    """SHA-256 of the design file's bytes, stored with every answer."""
    source: str
    """Where the design was read from (a path, or ``<string>``)."""
    phase_settings: dict[str, Any]
    """Each registered phase's settings object (from its own design sections), by name."""

    def completion_url(self, code: str) -> str | None:
        """The redirect after the study with ``code`` filled in, or None to show the code."""
        return self.redirect_url.replace("{code}", code) if self.redirect_url else None


_OPTIONAL_IN = {"study": {"world": ""}}
"""Fields the shipped default does not write, by section, with their default (it stays as
it was)."""


def _default_table() -> dict[str, Any]:
    text = resources.files(__package__).joinpath(DEFAULT_DESIGN_NAME).read_text("utf-8")
    return tomllib.loads(text)


def _phase_fields() -> dict[str, dict[str, Validator]]:
    """Every registered phase's sections and their validators."""
    sections: dict[str, dict[str, Validator]] = {}
    for name in PHASES:
        sections.update(load_phase(name).design_fields)
    return sections


def _check(table: dict[str, Any], defaults: dict[str, Any], source: str,
           lines: KeyLines) -> tuple[dict[str, Any], list[str]]:
    """Merge ``table`` over ``defaults`` field by field; return the values and the errors:
    the study's own sections by the schema, each phase's by its validators."""
    phase_fields = _phase_fields()
    schema = read_design_schema(phase_fields)
    own = {}
    for section in schema["properties"]:
        if section not in phase_fields:
            default = {**_OPTIONAL_IN.get(section, {}), **defaults.get(section, {})}
            given = table.get(section, {})
            own[section] = {**default, **given} if isinstance(given, dict) else given
    merged = {**table, **own}
    errors = [refusal(source, lines, path, message)
              for path, message in schema_errors(merged, schema)]
    values: dict[str, Any] = {f"{section}.{key}": value for section, fields in own.items()
                              if isinstance(fields, dict) for key, value in fields.items()}
    for section, fields in phase_fields.items():
        given = table.get(section, {})
        given = given if isinstance(given, dict) else {}
        for key in given:
            if key not in fields:
                errors.append(refusal(source, lines, [section, key], "unknown field; "
                                      "expected one of " + ", ".join(fields)))
        for key, (valid, expected) in fields.items():
            value = given.get(key, defaults[section].get(key))
            if not valid(value):
                errors.append(refusal(source, lines, [section, key],
                                      f"{value!r} is not valid; expected {expected}"))
            values[f"{section}.{key}"] = value
    if not errors and values["completion.code"] == values["completion.early_code"]:
        errors.append(refusal(source, lines, ["completion", "early_code"],
                              f"{values['completion.early_code']!r} equals completion.code; "
                              "expected a different code, so early ends can be told"))
    return values, errors


def _phase_settings(values: dict[str, Any], source: str,
                    lines: KeyLines) -> tuple[dict[str, Any], list[str]]:
    """Each registered phase's settings from its valid sections, and its errors (each a
    phase's ``section.key: message``, given its file and line here)."""
    settings: dict[str, Any] = {}
    errors: list[str] = []
    for name in PHASES:
        phase = load_phase(name)
        if phase.settings is None:
            continue
        own = {key: value for key, value in values.items()
               if key.partition(".")[0] in phase.design_fields}
        settings[name], found = phase.settings(own)
        for error in found:
            field, _, message = error.partition(": ")
            errors.append(refusal(source, lines, field.split("."), message))
    return settings, errors


def _world(values: dict[str, Any], source: str,
           lines: KeyLines) -> tuple[Path | None, list[str]]:
    """The design's world file (None: Pharmacy World), checked, and the errors."""
    named = values["study.world"].strip()
    if not named:
        return None, []
    path = Path(named)
    if not path.is_absolute() and source != "<string>":
        path = Path(source).parent / path
    if not path.is_file():
        return None, [refusal(source, lines, ["study", "world"],
                              f"{named!r} is not a world file: {str(path)!r} does not exist; "
                              "expected a world file's path (relative: to the design file)")]
    try:
        load_world(path)  # its rules and its grid: what the replays and the play phase use
    except (OSError, ValueError) as error:
        return None, [refusal(source, lines, ["study", "world"],
                              f"{named!r} is not a world file: {error}")]
    return path.resolve(), []


def parse_design(text: str, source: str = "<string>") -> StudyDesign:
    """Validate a design's TOML text (fields it omits take the default's values)."""
    if not isinstance(text, str):
        raise TypeError(f"design text must be a str, not {type(text).__name__}")
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise DesignError(f"{source}: not valid TOML: {error}") from None
    lines = key_lines(text)
    values, errors = _check(table, _default_table(), source, lines)
    if errors:
        raise DesignError(f"{source}: bad study design:\n  " + "\n  ".join(errors))
    phase_settings, errors = _phase_settings(values, source, lines)
    world, found = _world(values, source, lines)
    errors += found
    if errors:
        raise DesignError(f"{source}: bad study design:\n  " + "\n  ".join(errors))
    return StudyDesign(
        title=values["study.title"],
        phases=tuple(values["study.phases"]),
        focal_agent=values["study.focal_agent"],
        comparison_agents=tuple(values["study.comparison_agents"]),
        conditions=tuple(values["study.conditions"]),
        condition_order=values["study.condition_order"],
        pair_order=values["study.pair_order"],
        assignment=values["study.assignment"],
        abandon_after_minutes=float(values["study.abandon_after_minutes"]),
        question=values["question.text"].strip(),
        answer_labels={k: values[f"question.{k}"] for k in ("first", "second", "both")},
        consent_version=values["consent.version"],
        consent_text=values["consent.text"].strip(),
        instructions_text=values["instructions.text"].strip(),
        layout=values["stimulus.layout"],
        playback_speed=float(values["stimulus.playback_speed"]),
        captions=values["stimulus.captions"],
        rewatch=values["stimulus.rewatch"],
        step_counter=values["stimulus.step_counter"],
        completion_code=values["completion.code"],
        early_code=values["completion.early_code"],
        redirect_url=values["completion.redirect_url"],
        database_url=values["storage.database_url"],
        replays=values["storage.replays"],
        world=world,
        sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(),
        source=source,
        phase_settings=phase_settings,
    )


def load_design(path: str | Path | None = None) -> StudyDesign:
    """Read and validate a design file; ``None`` reads the shipped default."""
    if path is None:
        text = resources.files(__package__).joinpath(DEFAULT_DESIGN_NAME).read_text("utf-8")
        return parse_design(text, DEFAULT_DESIGN_NAME)
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"study design {str(path)!r} does not exist")
    return parse_design(path.read_text("utf-8"), str(path))
