"""The checks of a phase's design fields, each a ``(check, expected)`` pair
(:data:`~study_server.journey_states.Validator`); the design's own sections are checked by
their JSON Schema (:mod:`study_server.design_schema`). Imports nothing of the server."""

from __future__ import annotations

from typing import Any

from study_server.journey_states import Validator

__all__ = ["TEXT", "is_text", "whole_number"]


def is_text(value: Any) -> bool:
    """Whether ``value`` is a string with something in it."""
    return isinstance(value, str) and value.strip() != ""


TEXT: Validator = (is_text, "a non-empty string")
"""A non-empty string."""


def whole_number(low: int, high: int, what: str = "") -> Validator:
    """A whole number (not a boolean) from ``low`` to ``high``; ``what`` names its unit."""
    return ((lambda value: isinstance(value, int) and not isinstance(value, bool)
             and low <= value <= high),
            f"a whole number {what + ' ' if what else ''}from {low} to {high}")
