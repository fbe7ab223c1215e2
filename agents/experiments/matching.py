"""Matching story events to action labels by word vectors (paper 6.2).

An event's words and each action label's words (the label with its building, e.g.
``Withdraw money Bank``) are turned into vectors and averaged; an event matches every action
whose cosine similarity reaches the threshold ``t``, so one event may match several actions.
Rules (SPEC section 8):

- the outcome events (Receive / Not Receive Prescription) keep their outcome mapping and are
  not matched;
- an event that matches no action is removed from the tree (as in the missing-information
  experiment);
- when one action matches several children of the current node, the most similar child wins
  (ties by tree order: see :mod:`agents.reward`);
- a match's confidence, used when rewards are weighted, is ``(cos - t) / (1 - t)``.

``Get examined`` exists in two buildings; its labels carry the building (``Get examined
Clinic``, ``Get examined Doctor's office``), as every in-building action's label does.
``Go inside``/``Go outside`` labels already name their building.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from agents.action_labels import ActionLabel
from agents.mapping import OUTCOME_SUCCESS, EventMapping, Trigger, trigger_name
from agents.numerics import DECIMALS, stable
from agents.word_vectors import tokenize

__all__ = [
    "EventMatch",
    "WEIGHTINGS",
    "describe_matches",
    "match_events",
    "matched_mapping",
    "similarity_matrix",
]


@dataclass(frozen=True)
class EventMatch:
    """One event matched to one action."""

    event: str
    action: str
    trigger: int
    cosine: float
    confidence: float


def _phrase_vector(text: str, vectors) -> np.ndarray | None:
    found = [v for v in (vectors.vector(w) for w in tokenize(text)) if v is not None]
    return np.mean(found, axis=0) if found else None


def similarity_matrix(events: Iterable[str], labels: Iterable[ActionLabel], vectors,
                      centre: bool = False) -> np.ndarray:
    """Cosine similarity ``[event, label]`` of the averaged word vectors.

    ``centre`` subtracts the mean of all phrase vectors first (GloVe's averages are all
    alike, median cosine about 0.75; centring spreads them).
    """
    events, labels = list(events), list(labels)
    phrases = [*events, *(label.text for label in labels)]
    rows = [_phrase_vector(p, vectors) for p in phrases]
    missing = [p for p, r in zip(phrases, rows, strict=True) if r is None]
    if missing:
        raise ValueError(f"no word of {missing} has a vector")
    matrix = np.array(rows)
    if centre:
        matrix = matrix - matrix.mean(axis=0)
    matrix /= np.linalg.norm(matrix, axis=1, keepdims=True)
    return stable(matrix[: len(events)] @ matrix[len(events):].T)


def match_events(events: Iterable[str], labels: list[ActionLabel], similarities: np.ndarray,
                 threshold: float) -> list[EventMatch]:
    """Every (event, action) pair with cosine at least ``threshold``."""
    if not 0.0 <= threshold < 1.0:
        raise ValueError(f"threshold must lie in [0, 1), got {threshold!r}")
    matches = []
    for i, event in enumerate(events):
        for j, label in enumerate(labels):
            cosine = float(similarities[i, j])
            if cosine >= threshold:
                matches.append(EventMatch(event, label.text, label.trigger, cosine,
                                          round((cosine - threshold) / (1.0 - threshold),
                                                DECIMALS)))
    return matches


WEIGHTINGS = ("none", "cosine", "confidence")
"""How a match's reward is weighted: in full, by its raw cosine, or by its confidence."""


def matched_mapping(hand_made: EventMapping, matches: Iterable[EventMatch],
                    weighting: str = "none") -> tuple[EventMapping, list[str]]:
    """The mapping the matcher produces, and the events it leaves unmatched.

    Outcome events keep their hand-made outcome triggers. ``weighting`` (one of
    :data:`WEIGHTINGS`) multiplies each match's reward by 1, its cosine or its confidence.
    """
    if weighting not in WEIGHTINGS:
        raise ValueError(f"unknown weighting {weighting!r}; expected one of {WEIGHTINGS}")
    by_event: dict[str, list[Trigger]] = {}
    for m in matches:
        weight = {"none": 1.0, "cosine": m.cosine, "confidence": m.confidence}[weighting]
        by_event.setdefault(m.event, []).append(Trigger(m.trigger, weight, m.cosine))
    triggers: dict[str, tuple[Trigger, ...]] = {}
    unmatched = []
    for event, hand in hand_made.triggers.items():
        if any(t.trigger >= OUTCOME_SUCCESS for t in hand):
            triggers[event] = hand
        elif event in by_event:
            triggers[event] = tuple(by_event[event])
        else:
            unmatched.append(event)
    return EventMapping(triggers), unmatched


def describe_matches(matches: Iterable[EventMatch]) -> dict[str, list[str]]:
    """Event -> ``action (cosine)`` strings, for reports."""
    out: dict[str, list[str]] = {}
    for m in sorted(matches, key=lambda m: (m.event, -m.cosine)):
        out.setdefault(m.event, []).append(f"{trigger_name(m.trigger)} ({m.cosine:.3f})")
    return out
