"""Checking a TOML file's table against a JSON Schema, and the one form of its refusals.

World files (:mod:`agents.world_file`), study designs (:mod:`study_server.design_schema`)
and the analysis's settings (:mod:`analysis.settings`) are checked by :mod:`jsonschema`
against a schema file beside their reader; a refusal names the file, the line
(:mod:`agents.toml_lines`) and the field: ``FILE: line N: FIELD: MESSAGE``.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from typing import Any

__all__ = ["field_name", "refusal_text", "schema_validator"]


def field_name(path: Sequence[str | int]) -> str:
    """A key path as the file would write it: ``actions.get_examined.at."Doctor's office"``,
    ``human[2].at``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            text = part if re.fullmatch(r"[A-Za-z0-9_-]+", part) else json.dumps(part)
            out += f".{text}" if out else text
    return out


def refusal_text(source: str, line: int | None, field: str, message: str) -> str:
    """``FILE: line N: FIELD: MESSAGE`` (without the line when none is known, without the
    field when the whole file is meant)."""
    where = f"{source}: line {line}" if line is not None else source
    return f"{where}: {field}: {message}" if field else f"{where}: {message}"


def _finite(_validator, finite, instance, _schema):
    # jsonschema takes 0.1 s to import: only when a file is checked
    from jsonschema import ValidationError

    if finite and isinstance(instance, float) and not math.isfinite(instance):
        yield ValidationError(f"{instance!r} is not finite")


def _whole(_checker, instance) -> bool:
    return isinstance(instance, int) and not isinstance(instance, bool)


def schema_validator(schema: dict[str, Any]):
    """A Draft 2020-12 validator of ``schema`` that also knows ``"finite": true`` (JSON
    Schema's numbers include the infinities and NaN, which TOML can write) and whose
    ``integer`` is a whole number as TOML writes one (JSON Schema's takes ``5.0`` too)."""
    # jsonschema takes 0.1 s to import: only when a file is checked
    from jsonschema import Draft202012Validator, validators

    types = Draft202012Validator.TYPE_CHECKER.redefine("integer", _whole)
    return validators.extend(Draft202012Validator, {"finite": _finite},
                             type_checker=types)(schema)
