"""The study design's own sections checked against ``design.schema.json`` (beside this
module) with :mod:`jsonschema`, as world files are against theirs; each refusal names the
file, the line (found by :mod:`agents.toml_lines`) and the field, as a world file's does:
``FILE: line N: FIELD: MESSAGE``.

The schema's lists of phases, comparison agents and conditions are filled in when it is read,
from the phase registry and :mod:`analysis.answers_schema`, where they are defined once. Each
phase's own sections are checked by that phase's validators (``design_fields``).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from importlib import resources
from typing import Any

from agents.toml_lines import KeyLines
from agents.toml_schema import field_name, refusal_text, schema_validator
from analysis.answers_schema import COMPARISON_AGENTS, CONDITIONS, PUBLISHED_AGENT_PATTERN
from study_server.journey_states import PHASES

__all__ = ["DESIGN_SCHEMA_NAME", "read_design_schema", "refusal", "schema_errors"]

DESIGN_SCHEMA_NAME = "design.schema.json"
"""The schema file, inside this package."""


def read_design_schema(phase_sections: Iterable[str] = ()) -> dict[str, Any]:
    """The design file's schema (a fresh copy), its lists filled in; ``phase_sections``: the
    registered phases' sections, known tables whose fields their phase checks."""
    text = resources.files(__package__).joinpath(DESIGN_SCHEMA_NAME).read_text("utf-8")
    schema = json.loads(text)
    words = {"phase": list(PHASES), "comparison_agent": list(COMPARISON_AGENTS),
             "condition": list(CONDITIONS)}
    schema["$defs"]["phase"] = {"enum": words["phase"]}
    schema["$defs"]["comparison_agent"] = {"anyOf": [
        {"enum": words["comparison_agent"]},
        {"type": "string", "pattern": f"^(?:{PUBLISHED_AGENT_PATTERN.pattern})$"}]}
    schema["$defs"]["condition"] = {"enum": words["condition"]}
    for section in schema["properties"].values():
        for field in section["properties"].values():
            for name, values in words.items():
                if "expected" in field:
                    field["expected"] = field["expected"].replace(
                        f"{{{name}}}", ", ".join(repr(v) for v in values))
    for section in phase_sections:
        schema["properties"].setdefault(section, {"type": "object"})
    schema["additionalProperties"] = False
    return schema


def refusal(source: str, lines: KeyLines, path: Sequence[str], message: str) -> str:
    """One refusal line: ``FILE: line N: FIELD: MESSAGE`` (no line: a default's value)."""
    line = lines.line(path) if tuple(path) in lines else None
    return refusal_text(source, line, f"[{path[0]}]" if len(path) == 1 else field_name(path),
                        message)


def schema_errors(table: dict[str, Any], schema: dict[str, Any]) -> list[tuple[list, str]]:
    """Each bad field of ``table`` (the file's sections, merged over the defaults'): its key
    path and what is wrong, in the schema's order, one per field."""
    checker = schema_validator(schema)
    found: dict[tuple, str] = {}
    for error in checker.iter_errors(table):
        path = [str(part) for part in list(error.absolute_path)[:2]]
        if error.validator == "additionalProperties" and len(path) <= 1:
            known = list(error.schema.get("properties", {}))
            for extra in [k for k in error.instance if k not in known]:
                what = "section" if not path else "field"
                found.setdefault((*path, extra), f"unknown {what}; expected one of "
                                 + ", ".join(known))
        elif len(path) == 1:
            found.setdefault(tuple(path), f"{error.instance!r} is not a table")
        elif len(path) == 2:
            section, key = path
            field = schema["properties"][section]["properties"][key]
            field = schema["$defs"][field["$ref"].rpartition("/")[2]] if "$ref" in field \
                else field
            found.setdefault(tuple(path), f"{table[section][key]!r} is not valid; expected "
                             f"{field['expected']}")
    return [(list(path), message) for path, message in found.items()]
