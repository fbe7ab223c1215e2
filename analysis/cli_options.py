"""Argument types for the numeric options of ``quixote analyze`` and ``quixote power``.

Each type parses its option's text and checks its range before any work is done: a bad
value (``--simulations 0``, ``--alpha 1.5``, ``--seed -3``) ends the command with one line
naming the option and what was expected, and exit status 2. An option that overrides a
setting of ``analysis.toml`` takes the setting's own range.

This module imports only the standard library and :mod:`analysis.numeric_range`, so
``quixote --help`` stays fast.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import NoReturn

from analysis.numeric_range import NumericRange

__all__ = ["in_range", "one_line_errors"]


def in_range(allowed: NumericRange) -> Callable[[str], int | float]:
    """An argparse ``type`` that reads a number within ``allowed``.

    Examples
    --------
    >>> parser = argparse.ArgumentParser(prog="quixote power")
    >>> _ = parser.add_argument("--simulations", type=in_range(NumericRange(True, 1)))
    >>> parser.parse_args(["--simulations", "4000"]).simulations
    4000
    """
    def number(text: str) -> int | float:
        try:
            return allowed.parse(text)
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    number.__name__ = "whole number" if allowed.whole else "number"
    return number


def one_line_errors(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Make ``parser`` refuse a bad command line in one line, as the commands refuse bad
    input: ``quixote power: error: argument --simulations: '0': expected ...``, exit 2
    (the usage stays in ``--help``)."""
    def error(message: str) -> NoReturn:
        parser.exit(2, f"{parser.prog}: error: {message}\n")

    parser.error = error  # type: ignore[method-assign]
    return parser
