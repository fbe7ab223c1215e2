"""The checks of a study design's fields, each a ``(check, expected)`` pair
(:data:`~study_server.journey_states.Validator`): the design's own sections
(:mod:`study_server.design`) and each phase's use the same ones. Imports nothing of the
server."""

from __future__ import annotations

import math
from typing import Any

from study_server.journey_states import Validator

__all__ = ["BOOLEAN", "TEXT", "choice", "is_text", "positive_number", "whole_number"]


def is_text(value: Any) -> bool:
    """Whether ``value`` is a string with something in it."""
    return isinstance(value, str) and value.strip() != ""


TEXT: Validator = (is_text, "a non-empty string")
"""A non-empty string."""
BOOLEAN: Validator = ((lambda value: isinstance(value, bool)), "true or false")
"""true or false."""


def choice(*options: str) -> Validator:
    """One of ``options``."""
    return (lambda value: value in options), "one of " + ", ".join(repr(o) for o in options)


def whole_number(low: int, high: int, what: str = "") -> Validator:
    """A whole number (not a boolean) from ``low`` to ``high``; ``what`` names its unit."""
    return ((lambda value: isinstance(value, int) and not isinstance(value, bool)
             and low <= value <= high),
            f"a whole number {what + ' ' if what else ''}from {low} to {high}")


def positive_number(what: str) -> Validator:
    """A finite number above zero, of ``what`` ("minutes")."""
    return ((lambda value: isinstance(value, int | float) and not isinstance(value, bool)
             and math.isfinite(value) and value > 0), f"a positive number of {what}")
