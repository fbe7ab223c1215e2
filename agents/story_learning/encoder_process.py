"""The sentence encoder loaded in a process of its own, while this one parses.

A one-shot command (``quixote stories learn``, ``stories evaluate``) pays for the encoder's
libraries before its first sentence: importing torch takes about 1.5 s and loading the model
a little more, spaCy and its model about 2 s, one after the other in one interpreter (imports
hold the interpreter's lock, so a thread does not help). Started first, :class:`EncoderProcess`
loads the encoder on the other core while this process loads spaCy and parses the stories;
the clustering sends the texts as soon as they are parsed, builds its other features while
they are encoded, and the embeddings come back through a pipe. The encoder, its files' check
and its vectors are those of :class:`~agents.story_learning.sentence_vectors.SentenceEncoder`,
unchanged. Its threads of torch sleep as soon as a batch's matrix products are done
(OpenMP's passive wait policy, unless the environment sets one): by default they spin for a
while, waiting for more work, on the core this process needs. The child sets the policy
before it imports torch (it is forked from a server that never loaded torch, see
:mod:`~agents.story_learning.worker_process`), and OpenMP reads it when torch loads it.

A server, which keeps the encoder loaded between requests, loads it in its own process
instead (:func:`~agents.story_learning.sentence_vectors.load_sentence_encoder`).
"""

from __future__ import annotations

import functools
import importlib.util
import os
import warnings
from collections.abc import Callable, Sequence

import numpy as np

from agents.story_learning.sentence_vectors import (
    EXTRA_MISSING,
    EXTRA_MODULES,
    SentenceEncoder,
    without_encoder_warning,
)
from agents.story_learning.worker_process import ClosedOnExit, WorkerProcess

__all__ = ["EncoderProcess", "start_sentence_encoder"]


class EncoderProcess(ClosedOnExit):
    """:class:`~agents.story_learning.sentence_vectors.SentenceEncoder` in a child process
    (a :class:`~agents.story_learning.worker_process.WorkerProcess`), started (and loading the
    model) at construction. ``encode`` waits for it (``submit`` sends the texts and waits
    later); ``close`` ends it (also a context manager)."""

    name = "minilm"

    def __init__(self) -> None:
        self._worker = WorkerProcess(_load_encoder, "the sentence encoder",
                                     os.environ.get("OMP_WAIT_POLICY", "PASSIVE"))

    def encode(self, texts: Sequence[str]) -> np.ndarray:
        """Unit vectors, one row per text (as ``SentenceEncoder.encode``)."""
        return self.submit(texts)()

    def submit(self, texts: Sequence[str]) -> Callable[[], np.ndarray]:
        """Send ``texts`` now and return the function that waits for their vectors: the
        child encodes while this process does other work."""
        answer = self._worker.submit(_encode, list(texts))

        def vectors() -> np.ndarray:
            kind, value = answer()
            if kind == "unloaded":  # as load_sentence_encoder: warn, go on without it
                warnings.warn(without_encoder_warning(value), stacklevel=3)
                return np.zeros((len(texts), 0))
            return value

        return vectors

    def close(self) -> None:
        self._worker.close()


@functools.cache
def _loaded_encoder() -> SentenceEncoder | str:
    """The child's encoder, loaded once for all its requests; or why it could not load."""
    encoder = SentenceEncoder()
    try:
        encoder.model  # noqa: B018 -- load now
    except ValueError as error:  # the extra, or a file that is not the pinned one
        return str(error)
    return encoder


def _load_encoder(wait_policy: str) -> None:
    """The child's start: the policy OpenMP reads when torch loads it, then the encoder."""
    os.environ["OMP_WAIT_POLICY"] = wait_policy
    _loaded_encoder()


def _encode(texts: list[str]) -> tuple[str, np.ndarray | str]:
    """In the child: ("vectors", the texts' vectors), or ("unloaded", why not)."""
    encoder = _loaded_encoder()
    if isinstance(encoder, str):
        return "unloaded", encoder
    return "vectors", encoder.encode(texts)


def start_sentence_encoder(name: str = "minilm") -> EncoderProcess | None:
    """An :class:`EncoderProcess` loading ``minilm`` now, or None for ``none`` and (with the
    same warning as :func:`~agents.story_learning.sentence_vectors.load_sentence_encoder`)
    when the ``embed`` extra is not installed."""
    if name == "none":
        return None
    if name != "minilm":
        raise ValueError(f"unknown sentence encoder {name!r}; expected minilm or none")
    if not all(importlib.util.find_spec(module) is not None for module in EXTRA_MODULES):
        warnings.warn(without_encoder_warning(EXTRA_MISSING), stacklevel=2)
        return None
    return EncoderProcess()

