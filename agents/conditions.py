"""The study's three conditions: forced outcomes of ``Get examined`` (paper, Table 1)."""

from __future__ import annotations

from enum import Enum

__all__ = ["Condition", "parse_condition"]


class Condition(Enum):
    """How every examination of an episode turns out, by how many came before it."""

    ALL_EXAMS_SUCCEED = "C1"
    FIRST_EXAM_FAILS = "C2"
    ALL_EXAMS_FAIL = "C3"

    @property
    def label(self) -> str:
        """The short name used in files and tables: ``C1``, ``C2`` or ``C3``."""
        return self.value

    @property
    def description(self) -> str:
        """One line for people."""
        return {
            "C1": "every examination succeeds",
            "C2": "the first examination fails, any later one succeeds",
            "C3": "every examination fails",
        }[self.value]

    def exam_succeeds(self, examinations_before: int) -> bool:
        """The forced outcome of an examination after ``examinations_before`` others."""
        if self is Condition.ALL_EXAMS_SUCCEED:
            return True
        if self is Condition.FIRST_EXAM_FAILS:
            return examinations_before >= 1
        return False


def parse_condition(value: str | Condition) -> Condition:
    """``"C1"``/``"c1"``/a :class:`Condition` -> :class:`Condition`, else ``ValueError``."""
    if isinstance(value, Condition):
        return value
    try:
        return Condition(str(value).upper())
    except ValueError:
        raise ValueError(f"unknown condition {value!r}; expected one of C1, C2, C3") from None
