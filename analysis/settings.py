"""The analysis's own settings, read from a file a researcher can edit.

The shipped defaults are ``analysis/data/analysis.toml`` (the equivalence margin, the
bootstrap and permutation counts, the power plan's target and conservative shares); a copy
passed as ``--settings FILE`` replaces them. Every field is checked; a bad one is refused
with a ``ValueError`` naming the file, the field and what was expected.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from analysis.numeric_range import NumericRange

__all__ = ["AnalysisSettings", "load_settings", "setting_range"]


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


def _whole(low: int, high: int) -> NumericRange:
    return NumericRange(whole=True, low=low, high=high)


def _between(low: float, high: float, low_included: bool = False,
             high_included: bool = False) -> NumericRange:
    return NumericRange(whole=False, low=low, high=high, low_included=low_included,
                        high_included=high_included)


# field -> (section, key, the values it may take)
_FIELDS = {
    "equivalence_margin": ("tests", "equivalence_margin", _between(0.0, 0.5)),
    "bootstrap": ("ranking", "bootstrap", _whole(1, 1_000_000)),
    "confidence": ("ranking", "confidence", _between(0.0, 1.0)),
    "ranking_seed": ("ranking", "seed", _whole(0, 2**63 - 1)),
    "permutations": ("participants", "permutations", _whole(1, 10_000_000)),
    "permutation_seed": ("participants", "seed", _whole(0, 2**63 - 1)),
    "target_power": ("power", "target_power", _between(0.0, 1.0)),
    "alpha": ("power", "alpha", _between(0.0, 1.0)),
    "shrink_towards_uniform": ("power", "shrink_towards_uniform",
                               _between(0.0, 1.0, True, True)),
    "exact_up_to": ("power", "exact_up_to", _whole(1, 2000)),
    "simulations": ("power", "simulations", _whole(1, 10_000_000)),
    "power_seed": ("power", "seed", _whole(0, 2**63 - 1)),
}


def setting_range(field: str) -> NumericRange:
    """The values the setting ``field`` (an :class:`AnalysisSettings` field) may take.

    Examples
    --------
    >>> setting_range("simulations").describe()
    'a whole number at least 1 and at most 10000000'
    """
    if field not in _FIELDS:
        raise ValueError(f"unknown setting {field!r}; expected one of {', '.join(_FIELDS)}")
    return _FIELDS[field][2]


def _check(source: str, field: str, value: Any) -> Any:
    section, key, allowed = _FIELDS[field]
    name = f"{source}: [{section}] {key}"
    if isinstance(value, bool) or not isinstance(value, int | float) or (
            allowed.whole and not isinstance(value, int)):
        raise ValueError(f"{name} = {value!r}: expected a "
                         f"{'whole' if allowed.whole else 'real'} number")
    if value not in allowed:
        raise ValueError(f"{name} = {value!r}: expected {allowed.describe()}")
    return int(value) if allowed.whole else float(value)


def load_settings(path: str | Path | None = None) -> AnalysisSettings:
    """Read and check the settings file (the shipped defaults when ``path`` is ``None``).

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
    values: dict[str, Any] = {}
    known = {(section, key) for section, key, *_rest in _FIELDS.values()}
    for section, table in document.items():
        if not isinstance(table, dict):
            raise ValueError(f"{source}: {section!r} is not a [section]")
        for key in table:
            if (section, key) not in known:
                raise ValueError(f"{source}: unknown setting [{section}] {key}; expected one "
                                 "of " + ", ".join(f"[{s}] {k}" for s, k in sorted(known)))
    for field, (section, key, *_rest) in _FIELDS.items():
        if key in document.get(section, {}):
            values[field] = _check(source, field, document[section][key])
    return AnalysisSettings(source=source, **values)
