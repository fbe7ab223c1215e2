"""The values a numeric setting or command-line option of the analysis may take.

One :class:`NumericRange` per setting lives in :mod:`analysis.settings`; the commands'
options that override a setting check against the same range (:mod:`analysis.cli_options`),
so a value refused in the settings file is refused on the command line too, with the same
words.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["NumericRange"]


@dataclass(frozen=True)
class NumericRange:
    """A whole or real number between two bounds, each included or not.

    Examples
    --------
    >>> simulations = NumericRange(whole=True, low=1, high=10_000_000)
    >>> simulations.describe()
    'a whole number at least 1 and at most 10000000'
    >>> 0 in simulations, 4000 in simulations
    (False, True)
    """

    whole: bool
    """Whether the value must be a whole number."""
    low: int | float
    """The lower bound."""
    high: int | float | None = None
    """The upper bound; ``None`` for none."""
    low_included: bool = True
    """Whether the lower bound itself is allowed."""
    high_included: bool = True
    """Whether the upper bound itself is allowed."""

    def __contains__(self, value: object) -> bool:
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        if self.whole and not isinstance(value, int):
            return False
        if not math.isfinite(value):
            return False
        above = value >= self.low if self.low_included else value > self.low
        below = self.high is None or (value <= self.high if self.high_included
                                      else value < self.high)
        return above and below

    def describe(self) -> str:
        """What is expected, in words: ``a whole number at least 1 and at most 2000``."""
        lower = f"{'at least' if self.low_included else 'above'} {self.low}"
        upper = ("" if self.high is None
                 else f" and {'at most' if self.high_included else 'below'} {self.high}")
        return f"{'a whole number ' if self.whole else ''}{lower}{upper}"

    def parse(self, text: str) -> int | float:
        """The number ``text`` writes, or a ``ValueError`` quoting it and what is expected.

        Examples
        --------
        >>> NumericRange(whole=False, low=0.0, high=1.0, low_included=False).parse("0.8")
        0.8
        >>> NumericRange(whole=True, low=1).parse("-3")
        Traceback (most recent call last):
        ...
        ValueError: '-3': expected a whole number at least 1
        """
        try:
            value: int | float = int(text) if self.whole else float(text)
        except ValueError:
            raise ValueError(f"{text!r} is not {'a whole number' if self.whole else 'a number'}"
                             f"; expected {self.describe()}") from None
        if value not in self:
            raise ValueError(f"{text!r}: expected {self.describe()}")
        return value
