"""Sentence vectors asked for ahead and kept, so that a text is encoded once for every stage.

``quixote stories learn`` encodes each sentence for the clustering (names masked) and for the
grounding's votes (persons made one, :func:`~agents.story_learning.grounding.vote_texts`).
The votes' texts follow from the stories alone, so the learner asks for them before it
parses: the encoder's process encodes them while this one parses and clusters, and when the
grounding asks, they are there. :class:`RememberingEncoder` keeps every vector it was given,
by text: a text two stages read (a sentence whose masked and neutral texts are the same) is
encoded once, and only the texts never asked for before are sent.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["RememberingEncoder"]


class RememberingEncoder:
    """A sentence encoder (``encode``, and ``submit`` when it runs in a process of its own,
    :class:`~agents.story_learning.encoder_process.EncoderProcess`) that encodes each
    distinct text once over all the requests it is given, in the order they are given."""

    def __init__(self, encoder) -> None:
        self.encoder = encoder
        self._known: dict[str, np.ndarray] = {}
        self._pending: list[tuple[list[str], Callable[[], np.ndarray]]] = []
        self._asked: set[str] = set()

    @property
    def name(self) -> str:
        return self.encoder.name

    def submit(self, texts: Sequence[str]) -> Callable[[], np.ndarray]:
        """Send the texts not asked for before now; return the function that waits for the
        vectors of ``texts``, one row per text."""
        texts = list(texts)
        new = [t for t in dict.fromkeys(texts) if t not in self._asked]
        if new:
            self._asked.update(new)
            later = (self.encoder.submit(new) if hasattr(self.encoder, "submit")
                     else lambda: self.encoder.encode(new))
            self._pending.append((new, later))
        return lambda: self._rows(texts)

    def encode(self, texts: Sequence[str]) -> np.ndarray:
        """The vectors of ``texts``, one row per text (waits for them)."""
        return self.submit(texts)()

    def _rows(self, texts: list[str]) -> np.ndarray:
        while any(t not in self._known for t in texts):
            asked, later = self._pending.pop(0)
            self._known.update(zip(asked, later(), strict=True))
        if not texts:
            width = next((len(v) for v in self._known.values()), 0)
            return np.zeros((0, width))
        return np.stack([self._known[t] for t in texts])
