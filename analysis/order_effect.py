"""The order-effect check: did participants favour the replay shown first (or second)?

Among answers that picked a side (``both`` left out), the number that picked the first replay
is tested against half with scipy's exact binomial test. The side comes from the button
pressed (``answer``) or, when that column is empty, from where Quixote was shown
(``quixote_position``) and the un-blinded choice. Answers where neither is known are left out
and counted; when no answer has a known side, the check is skipped with a message (the
paper's counts are such a case).

This check pools answers as if they were independent; a participant gives up to three, and
participants lean their own ways, so its false-positive rate exceeds 5% (9.4% in simulated
studies at an intra-participant correlation of 0.42). :mod:`analysis.participant_tests`
holds the participant-level test the report reads for inference; this one stays as a
description of the answers.

The check is run over all answers and per comparison. Quixote's position is randomised (or
balanced) by the study server, so a preference for one agent does not by itself make one
side win; with a badly unbalanced position it would, so read the result beside the position
counts.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import pandas as pd
from scipy import stats

from analysis.answers_schema import study_comparisons
from analysis.loading import without_preview

__all__ = ["OrderEffect", "order_effect_frame", "order_effects", "shown_side_chosen"]

_SIDE_BY_POSITION = {(1, "quixote"): "first", (1, "other"): "second",
                     (2, "quixote"): "second", (2, "other"): "first"}


@dataclass(frozen=True)
class OrderEffect:
    """The binomial test of first against second position, over one set of answers."""

    scope: str
    """``all``, ``baseline`` or ``human``: which answers were tested."""
    first: int
    """Answers that picked the replay shown first."""
    second: int
    """Answers that picked the replay shown second."""
    ties: int
    """Answers of ``both``, left out of the test."""
    unknown: int
    """Answers whose side is unknown, left out of the test."""
    pvalue: float | None
    """Two-sided exact binomial p-value against 1/2; ``None`` when skipped."""
    skipped: str | None
    """Why the test was not run, or ``None``."""

    @property
    def first_share(self) -> float | None:
        """Share of the sided answers that picked the first replay."""
        sided = self.first + self.second
        return self.first / sided if sided else None


def shown_side_chosen(answers: pd.DataFrame) -> pd.Series:
    """Per answer: ``first``, ``second``, ``both``, or ``None`` when the side is unknown."""
    sides = []
    for button, position, choice in zip(answers["answer"], answers["quixote_position"],
                                        answers["choice"], strict=True):
        if isinstance(button, str):
            sides.append(button)
        elif choice == "both":
            sides.append("both")
        elif position is pd.NA or pd.isna(position):
            sides.append(None)
        else:
            sides.append(_SIDE_BY_POSITION[(int(position), choice)])
    return pd.Series(sides, index=answers.index, dtype=object)


def _order_effect(scope: str, sides: pd.Series) -> OrderEffect:
    first, second = int((sides == "first").sum()), int((sides == "second").sum())
    ties, unknown = int((sides == "both").sum()), int(sides.isna().sum())
    skipped = None
    if first + second == 0:
        if unknown:
            skipped = ("positions unknown: no answer records which replay was shown first "
                       "and which was chosen")
        else:
            skipped = "every answer was 'both'" if ties else "no answers"
    pvalue = None if skipped else float(stats.binomtest(first, first + second, 0.5).pvalue)
    return OrderEffect(scope=scope, first=first, second=second, ties=ties, unknown=unknown,
                       pvalue=pvalue, skipped=skipped)


def order_effects(answers: pd.DataFrame) -> tuple[OrderEffect, ...]:
    """The order-effect check over all counted answers, then per comparison.

    Examples
    --------
    >>> answers = pd.DataFrame({"comparison": ["baseline"] * 3, "choice": ["quixote"] * 3,
    ...                         "answer": [None] * 3, "quixote_position": [1, 1, 2]})
    >>> effect = order_effects(answers)[0]
    >>> (effect.first, effect.second, effect.pvalue)
    (2, 1, 1.0)
    """
    counted = without_preview(answers)
    sides = shown_side_chosen(counted)
    effects = [_order_effect("all", sides)]
    for comparison in study_comparisons(counted["comparison"].dropna()):
        effects.append(_order_effect(comparison, sides[counted["comparison"] == comparison]))
    return tuple(effects)


def order_effect_frame(effects: tuple[OrderEffect, ...]) -> pd.DataFrame:
    """Order-effect results as a DataFrame, one row per scope."""
    return pd.DataFrame([asdict(e) | {"first_share": e.first_share} for e in effects])
