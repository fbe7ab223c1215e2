"""Participants, not answers: tests whose unit is the participant.

A participant gives up to three answers, and participants have their own leanings (some
favour the replay shown first, some are generous with "both"). Tests that pool answers as
if independent then reject a true null too often: with participants who each lean towards
"first" by their own amount but not on average, the pooled binomial order-effect test
rejected in 11% of simulated studies at an intra-participant correlation of 0.42, not 5%.

Here each participant contributes one number, ``d`` = (answers one way) - (answers the
other way), and the test is a permutation of participants: under the null each
participant's ``d`` is as likely to have the opposite sign, so the null distribution of
``sum(d)`` comes from flipping whole participants' signs at random (all ``2^m`` flips when
they are few). The two tests:

- :func:`participant_order_effect`: ``d`` = chose the first replay - chose the second.
- :func:`participant_preference`: for one comparison, pooled over the conditions,
  ``d`` = chose Quixote - chose the other agent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from analysis.loading import without_preview
from analysis.order_effect import shown_side_chosen

__all__ = [
    "ParticipantTest",
    "participant_order_effect",
    "participant_preference",
    "sign_flip_pvalue",
]


@dataclass(frozen=True)
class ParticipantTest:
    """A sign-flip test over participants."""

    scope: str
    """``order`` or the comparison agent (``baseline``, ``human``, ...)."""
    participants: int
    """Participants with at least one answer counted (``d`` may be 0)."""
    for_count: int
    """Answers one way (the first replay; Quixote)."""
    against_count: int
    """Answers the other way (the second replay; the other agent)."""
    pvalue: float | None
    """Two-sided sign-flip p-value; ``None`` when skipped."""
    method: str
    """``exact`` (every flip) or ``N random flips``."""
    skipped: str | None = None
    """Why the test was not run."""


def sign_flip_pvalue(differences: np.ndarray, permutations: int = 10000,
                     rng: np.random.Generator | int | None = 0) -> tuple[float, str]:
    """Two-sided p-value of ``sum(differences) = 0`` by flipping participants' signs.

    scipy's :func:`~scipy.stats.permutation_test` of ``|sum|`` over sign flips (its
    one-sample ``samples`` permutations): exact (every one of the ``2^m`` flips of the ``m``
    non-zero differences) when that is at most ``permutations``; otherwise ``permutations``
    random flips, with the observed flip counted (``(1 + hits) / (1 + permutations)``, never
    0). The zeros are left out first: their flips change no sum, only how many there are.

    Examples
    --------
    >>> sign_flip_pvalue(np.array([1, 1, 1]))  # 2 of the 8 flips are as extreme
    (0.25, 'exact')
    """
    values = np.asarray(differences, dtype=float)
    values = values[values != 0]
    if values.size == 0:
        return 1.0, "exact"
    exact = 2 ** values.size <= permutations  # as scipy decides
    method = "exact" if exact else f"{permutations} random flips"
    if values.size == 1:  # both flips are as extreme (scipy wants two observations)
        return 1.0, method
    result = stats.permutation_test(
        (values,), _absolute_sum, permutation_type="samples", vectorized=True,
        n_resamples=permutations, alternative="greater", batch=4096,
        rng=np.random.default_rng(rng))
    return float(result.pvalue), method


def _absolute_sum(values: np.ndarray, axis: int) -> np.ndarray:
    return np.abs(values.sum(axis=axis))


def _test(scope: str, per_participant: pd.DataFrame, permutations: int,
          rng: np.random.Generator | int | None, unknown: str) -> ParticipantTest:
    totals = per_participant.sum()
    for_count, against = int(totals.get("for", 0)), int(totals.get("against", 0))
    if len(per_participant) == 0 or for_count + against == 0:
        return ParticipantTest(scope=scope, participants=len(per_participant),
                               for_count=for_count, against_count=against, pvalue=None,
                               method="-", skipped=unknown)
    differences = (per_participant["for"] - per_participant["against"]).to_numpy()
    pvalue, method = sign_flip_pvalue(differences, permutations, rng)
    return ParticipantTest(scope=scope, participants=len(per_participant),
                           for_count=for_count, against_count=against, pvalue=pvalue,
                           method=method)


def _participants(answers: pd.DataFrame) -> pd.Series:
    if "participant" in answers.columns:
        return answers["participant"].astype(str)
    return pd.Series([f"answer {i}" for i in range(len(answers))], index=answers.index)


def participant_order_effect(answers: pd.DataFrame, permutations: int = 10000,
                             rng: np.random.Generator | int | None = 0) -> ParticipantTest:
    """Did participants favour the replay shown first? One ``d`` per participant.

    Examples
    --------
    >>> answers = pd.DataFrame({"participant": ["p1", "p1", "p2"], "choice": ["quixote"] * 3,
    ...                         "answer": ["first", "first", "second"],
    ...                         "quixote_position": [1, 1, 2]})
    >>> test = participant_order_effect(answers)
    >>> (test.participants, test.for_count, test.against_count, test.pvalue)
    (2, 2, 1, 1.0)
    """
    counted = without_preview(answers)
    sides = shown_side_chosen(counted)
    frame = pd.DataFrame({"participant": _participants(counted),
                          "for": (sides == "first").astype(int),
                          "against": (sides == "second").astype(int)})
    frame = frame[sides.notna().to_numpy()]
    per = frame.groupby("participant")[["for", "against"]].sum()
    return _test("order", per, permutations, rng,
                 "positions unknown: no answer records which replay was shown first")


def participant_preference(answers: pd.DataFrame, comparison: str, permutations: int = 10000,
                           rng: np.random.Generator | int | None = 0) -> ParticipantTest:
    """Was Quixote chosen over ``comparison``, pooled over conditions, per participant?

    Examples
    --------
    >>> answers = pd.DataFrame({"participant": ["p1", "p2", "p3"], "comparison": ["human"] * 3,
    ...                         "choice": ["other", "other", "both"]})
    >>> test = participant_preference(answers, "human")
    >>> (test.for_count, test.against_count, test.pvalue, test.method)
    (0, 2, 0.5, 'exact')
    """
    counted = without_preview(answers)
    chosen = counted[counted["comparison"] == comparison]
    frame = pd.DataFrame({"participant": _participants(chosen),
                          "for": (chosen["choice"] == "quixote").astype(int),
                          "against": (chosen["choice"] == "other").astype(int)})
    per = frame.groupby("participant")[["for", "against"]].sum()
    return _test(comparison, per, permutations, rng, "no answer chose one agent")
