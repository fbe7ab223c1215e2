"""Subcommands of ``quixote`` contributed by the ``study_server`` package."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's subcommands to the ``quixote`` parser."""
