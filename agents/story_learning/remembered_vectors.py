"""Sentence vectors asked for ahead and kept, so that a text is encoded once for every stage.

``quixote stories learn`` encodes each sentence for the clustering (names masked) and for the
grounding's votes (persons made one, :func:`~agents.story_learning.grounding.vote_texts`).
The votes' texts follow from the stories alone, so the learner asks for them before it
parses: the encoder's process encodes them while this one parses and clusters, and when the
grounding asks, they are there. :class:`RememberingEncoder` keeps every vector it was given,
by text: a text two stages read (a sentence whose masked and neutral texts are the same) is
encoded once, and only the texts never asked for before are sent.

The workbench, a long-lived server whose threads relearn a project after every edit, keeps
vectors across learns with :class:`KeptVectors`: a corpus edited in one story encodes that
story's sentences, not the corpus, and a bounded number of texts is kept.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["KEPT_TEXTS", "KeptVectors", "RememberingEncoder"]

KEPT_TEXTS = 100_000
"""How many distinct texts' vectors :class:`KeptVectors` keeps by default (384 float64 each:
about 310 MB at most)."""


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


class KeptVectors:
    """A sentence encoder (``encode``) shared by threads that encodes only the texts whose
    vectors it does not keep, and keeps those of the ``most`` texts used last. One thread
    encodes at a time (the encoder uses every core it is given)."""

    def __init__(self, encoder, most: int = KEPT_TEXTS) -> None:
        if most < 1:
            raise ValueError(f"most must be at least 1, got {most}")
        self.encoder = encoder
        self.most = most
        self._known: OrderedDict[str, np.ndarray] = OrderedDict()
        self._lock = threading.Lock()

    @property
    def name(self) -> str:
        return self.encoder.name

    def encode(self, texts: Sequence[str]) -> np.ndarray:
        """The vectors of ``texts``, one row per text, as the wrapped encoder gives them."""
        texts = list(texts)
        distinct = list(dict.fromkeys(texts))
        with self._lock:
            new = [t for t in distinct if t not in self._known]
            found = ({text: row.copy() for text, row in zip(  # a row of its own: one
                new, self.encoder.encode(new), strict=True)} if new else {})  # dropped frees it
            for text in distinct:
                if text in found:
                    self._known[text] = found[text]
                else:
                    found[text] = self._known[text]
                self._known.move_to_end(text)
            while len(self._known) > self.most:
                self._known.popitem(last=False)
        if not texts:
            return self.encoder.encode([])
        return np.stack([found[t] for t in texts])
