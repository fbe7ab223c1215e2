"""The installed package's version, as its metadata says (``pyproject.toml``'s): what a
trained policy, a replay and ``quixote --version`` record."""

from __future__ import annotations

from functools import cache
from importlib.metadata import PackageNotFoundError, version

__all__ = ["DISTRIBUTION", "package_version"]

DISTRIBUTION = "quixote-study"
"""The distribution's name in ``pyproject.toml``."""


@cache
def package_version() -> str:
    """The installed version of :data:`DISTRIBUTION` (``0.1.0``), ``unknown`` when the code
    runs from a folder that was never installed."""
    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return "unknown"
