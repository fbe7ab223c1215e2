"""The analysis's own settings, read from a file a researcher can edit.

The shipped defaults are ``analysis/data/analysis.toml`` (the equivalence margin, the
bootstrap and permutation counts, the power plan's target and conservative shares); a copy
passed as ``--settings FILE`` replaces them. Every field is checked against the JSON Schema
``analysis/data/analysis.schema.json`` (which also gives each setting's range to the
commands' options); a bad one is refused with a ``ValueError`` written
``FILE: line N: FIELD: ...``, as a world file's refusal is, saying what was expected.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from agents.toml_lines import KeyLines, key_lines
from agents.toml_schema import field_name, refusal_text, schema_validator
from analysis.numeric_range import NumericRange

__all__ = ["AnalysisSettings", "SCHEMA_NAME", "load_settings", "read_settings_schema",
           "setting_range"]


@dataclass(frozen=True)
class AnalysisSettings:
    """Every setting of ``analysis.toml`` (see the file for what each means)."""

    equivalence_margin: float = 0.15
    """Half-width around an even split of decisive answers that counts as "as humanlike"."""
    bootstrap: int = 1000
    """Participant-bootstrap resamples of the ranking."""
    confidence: float = 0.95
    """Level of the ranking's intervals."""
    ranking_seed: int = 0
    """Seed of the ranking's bootstrap."""
    permutations: int = 10000
    """Random sign flips of participants per participant-level test."""
    permutation_seed: int = 0
    """Seed of the sign flips."""
    target_power: float = 0.8
    """The power the plan aims for."""
    alpha: float = 0.05
    """Significance level of the plan's tests."""
    shrink_towards_uniform: float = 0.5
    """How far the conservative shares move the paper's back towards uniform."""
    exact_up_to: int = 400
    """Largest cell size whose power is computed by exact enumeration."""
    simulations: int = 4000
    """Simulated studies for the family-wide probabilities."""
    power_seed: int = 0
    """Seed of those simulations."""
    source: str = "analysis/data/analysis.toml"
    """The file the settings came from."""


# field -> (section, key) of the file; the values each may take are the schema's
_FIELDS = {
    "equivalence_margin": ("tests", "equivalence_margin"),
    "bootstrap": ("ranking", "bootstrap"),
    "confidence": ("ranking", "confidence"),
    "ranking_seed": ("ranking", "seed"),
    "permutations": ("participants", "permutations"),
    "permutation_seed": ("participants", "seed"),
    "target_power": ("power", "target_power"),
    "alpha": ("power", "alpha"),
    "shrink_towards_uniform": ("power", "shrink_towards_uniform"),
    "exact_up_to": ("power", "exact_up_to"),
    "simulations": ("power", "simulations"),
    "power_seed": ("power", "seed"),
}
SCHEMA_NAME = "analysis.schema.json"
"""The settings file's JSON Schema, in ``analysis/data/``."""


@cache
def _schema_text() -> str:
    return resources.files("analysis").joinpath("data", SCHEMA_NAME).read_text("utf-8")


def read_settings_schema() -> dict[str, Any]:
    """The JSON Schema of settings files (a fresh copy each call)."""
    return json.loads(_schema_text())


def _range(schema: dict[str, Any]) -> NumericRange:
    """The values one setting's schema allows, as a range."""
    low_included = "minimum" in schema
    high_included = "maximum" in schema
    return NumericRange(whole=schema["type"] == "integer",
                        low=schema["minimum" if low_included else "exclusiveMinimum"],
                        high=schema.get("maximum" if high_included else "exclusiveMaximum"),
                        low_included=low_included, high_included=high_included)


def setting_range(field: str) -> NumericRange:
    """The values the setting ``field`` (an :class:`AnalysisSettings` field) may take, as
    the schema says.

    Examples
    --------
    >>> setting_range("simulations").describe()
    'a whole number at least 1 and at most 10000000'
    """
    if field not in _FIELDS:
        raise ValueError(f"unknown setting {field!r}; expected one of {', '.join(_FIELDS)}")
    section, key = _FIELDS[field]
    return _range(read_settings_schema()["properties"][section]["properties"][key])


def _refusal(source: str, lines: KeyLines, error, schema: dict[str, Any]) -> str:
    """The first schema error, named by file, line and field."""
    path = [str(part) for part in error.absolute_path]
    if error.validator == "additionalProperties":
        known = sorted((s, k) for s, table in schema["properties"].items()
                       for k in table["properties"])
        extra = sorted(set(error.instance) - set(error.schema["properties"]))[0]
        what = "section" if not path else "setting"
        return refusal_text(source, lines.line([*path, extra]), field_name([*path, extra]),
                            f"unknown {what}; expected one of "
                            + ", ".join(f"{s}.{k}" for s, k in known))
    if len(path) == 1:
        return refusal_text(source, lines.line(path), f"[{path[0]}]",
                            f"{error.instance!r} is not a [section]")
    allowed = _range(error.schema)
    kind = "a whole number" if allowed.whole else "a real number"
    expected = allowed.describe() if allowed.whole else f"{kind} {allowed.describe()}"
    return refusal_text(source, lines.line(path), field_name(path),
                        f"{error.instance!r} is not valid; expected {expected}")


def load_settings(path: str | Path | None = None) -> AnalysisSettings:
    """Read and check the settings file (the shipped defaults when ``path`` is ``None``)
    against ``analysis/data/analysis.schema.json``.

    Examples
    --------
    >>> load_settings().equivalence_margin
    0.15
    """
    if path is None:
        text = resources.files("analysis").joinpath("data", "analysis.toml").read_text(
            encoding="utf-8")
        source = "analysis/data/analysis.toml"
    else:
        source = str(path)
        try:
            text = Path(path).read_text(encoding="utf-8")
        except UnicodeDecodeError as error:
            raise ValueError(f"{source}: byte {error.start} is not UTF-8; expected a UTF-8 "
                             "TOML file") from None
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{source}: {error}; expected a TOML settings file") from None
    schema = read_settings_schema()
    error = next(iter(schema_validator(schema).iter_errors(document)), None)
    if error is not None:
        raise ValueError(_refusal(source, key_lines(text), error, schema))
    values: dict[str, Any] = {}
    for field, (section, key) in _FIELDS.items():
        if key in document.get(section, {}):
            value = document[section][key]
            values[field] = int(value) if isinstance(value, int) else float(value)
    return AnalysisSettings(source=source, **values)
