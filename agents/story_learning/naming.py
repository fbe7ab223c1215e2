"""Readable names for learned events: the medoid sentence's verb and object ("pay for food")."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.story_learning.parsing import SentenceFeatures

__all__ = ["PERSON", "distinct_names", "event_name", "medoid"]

PERSON = "someone"
"""The word a name uses for a person as object (\"examine someone\"): a character, not
something the sentence says about the errand."""


def medoid(similarity: np.ndarray, weights: Sequence[int] | None = None) -> int:
    """Index of the member most similar to all the others (``similarity``: members x members;
    ``weights``: how many sentences each member stands for)."""
    w = np.ones(len(similarity)) if weights is None else np.asarray(weights, dtype=float)
    return int(np.argmax(similarity @ w))


def event_name(features: SentenceFeatures, fallback: str) -> str:
    """Verb, preposition and object of one sentence ("walk into bank"), with its negation and
    the object's adjectives ("not give prescription", "buy weak medicine"); its first content
    lemmas when the parse found no verb; ``fallback`` when it has no content at all."""
    if features.verb:
        words = ["not", features.verb] if features.negated else [features.verb]
        if features.object and features.object != "person":
            if features.preposition:
                words.append(features.preposition)
            words += [*features.modifiers, features.object]
        elif features.object == "person" and features.preposition:
            words += [features.preposition, PERSON]
        elif features.object == "person":
            words.append(PERSON)
        return " ".join(words)
    if features.lemmas:
        return " ".join(features.lemmas[:3])
    return fallback


def distinct_names(names: Sequence[str]) -> list[str]:
    """``names`` with repeats numbered ("pay for food", "pay for food 2")."""
    seen: dict[str, int] = {}
    out = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name} {seen[name]}")
    while len(set(out)) != len(out):  # a numbered name that was also written as such
        out = [n if out.count(n) == 1 or i == out.index(n) else f"{n}'" for i, n in
               enumerate(out)]
    return out
