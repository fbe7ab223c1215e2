"""Vectors asked for ahead and kept: each distinct text is encoded once over all requests."""

from __future__ import annotations

import numpy as np

from agents.story_learning.remembered_vectors import RememberingEncoder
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
