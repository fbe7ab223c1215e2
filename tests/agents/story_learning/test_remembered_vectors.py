"""Vectors asked for ahead and kept: each distinct text is encoded once over all requests
(and, for the workbench's threads, once while it is among the texts used last)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from agents.story_learning.remembered_vectors import KeptVectors, RememberingEncoder
from agents.story_learning.sentence_vectors import SentenceEncoder


class _Recording(SentenceEncoder):
    """The real encoder, writing down the texts of each request."""

    def __init__(self) -> None:
        super().__init__()
        self.requests: list[list[str]] = []

    def encode(self, texts):
        self.requests.append(list(texts))
        return super().encode(texts)


def test_each_text_is_encoded_once_over_requests_and_rows_follow_the_texts():
    recording = _Recording()
    remembering = RememberingEncoder(recording)
    first = remembering.submit(["I left.", "She paid.", "I left."])
    assert recording.requests == []  # an encoder in this process encodes when asked
    second = remembering.encode(["She paid.", "He walked home."])
    assert recording.requests == [["I left.", "She paid."], ["He walked home."]]
    alone = SentenceEncoder().encode(["I left.", "She paid.", "He walked home."])
    np.testing.assert_allclose(first(), alone[[0, 1, 0]], atol=5e-3)
    np.testing.assert_allclose(second, alone[[1, 2]], atol=5e-3)
    assert remembering.encode([]).shape == (0, 384)
    assert len(recording.requests) == 2


def test_kept_vectors_encode_each_text_once_while_it_is_among_the_last_used():
    recording = _Recording()
    kept = KeptVectors(recording, most=3)
    first = kept.encode(["I left.", "She paid.", "I left."])
    again = kept.encode(["She paid.", "He walked home."])
    assert recording.requests == [["I left.", "She paid."], ["He walked home."]]
    alone = SentenceEncoder().encode(["I left.", "She paid.", "He walked home."])
    np.testing.assert_array_equal(first, np.stack([first[0], first[1], first[0]]))
    np.testing.assert_allclose(first, alone[[0, 1, 0]], atol=5e-3)
    np.testing.assert_allclose(again, alone[[1, 2]], atol=5e-3)
    kept.encode(["The nurse examined me."])  # four texts: the one used longest ago goes
    kept.encode(["She paid.", "I left."])
    assert recording.requests[-2:] == [["The nurse examined me."], ["I left."]]
    assert kept.encode([]).shape == (0, 384)
    with pytest.raises(ValueError, match="at least 1"):
        KeptVectors(recording, most=0)


def test_kept_vectors_give_threads_the_same_vectors_encoding_each_text_once():
    recording = _Recording()
    kept = KeptVectors(recording)
    texts = [f"I walked {n} blocks to the bank." for n in range(40)]
    results: list[np.ndarray] = []
    threads = [threading.Thread(target=lambda: results.append(kept.encode(texts)))
               for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert [len(r) for r in recording.requests] == [40]
    assert len(results) == 4 and all(np.array_equal(r, results[0]) for r in results)
