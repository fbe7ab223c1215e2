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

__all__ = ["AnalysisSettings", "load_settings"]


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


# field -> (section, key, type, lower bound, upper bound, bounds included)
_FIELDS = {
    "equivalence_margin": ("tests", "equivalence_margin", float, 0.0, 0.5, (False, False)),
    "bootstrap": ("ranking", "bootstrap", int, 1, 1_000_000, (True, True)),
    "confidence": ("ranking", "confidence", float, 0.0, 1.0, (False, False)),
    "ranking_seed": ("ranking", "seed", int, 0, 2**63 - 1, (True, True)),
    "permutations": ("participants", "permutations", int, 1, 10_000_000, (True, True)),
    "permutation_seed": ("participants", "seed", int, 0, 2**63 - 1, (True, True)),
    "target_power": ("power", "target_power", float, 0.0, 1.0, (False, False)),
    "alpha": ("power", "alpha", float, 0.0, 1.0, (False, False)),
    "shrink_towards_uniform": ("power", "shrink_towards_uniform", float, 0.0, 1.0,
                               (True, True)),
    "exact_up_to": ("power", "exact_up_to", int, 1, 2000, (True, True)),
    "simulations": ("power", "simulations", int, 1, 10_000_000, (True, True)),
    "power_seed": ("power", "seed", int, 0, 2**63 - 1, (True, True)),
}


def _check(source: str, field: str, value: Any) -> Any:
    section, key, kind, low, high, (low_in, high_in) = _FIELDS[field]
    name = f"{source}: [{section}] {key}"
    whole = kind is int
    if isinstance(value, bool) or not isinstance(value, int | float) or (
            whole and not isinstance(value, int)):
        raise ValueError(f"{name} = {value!r}: expected a {'whole' if whole else 'real'} "
                         "number")
    above = value >= low if low_in else value > low
    below = value <= high if high_in else value < high
    if not (above and below):
        lower = f"{'at least' if low_in else 'above'} {low}"
        upper = f"{'at most' if high_in else 'below'} {high}"
        raise ValueError(f"{name} = {value!r}: expected {'a whole number ' if whole else ''}"
                         f"{lower} and {upper}")
    return kind(value)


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
