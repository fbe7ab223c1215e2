"""The sentence encoder loaded in processes of its own, while this one parses.

A one-shot command (``quixote stories learn``, ``stories evaluate``) pays for the encoder's
libraries before its first sentence: importing torch takes about 1.5 s and loading the model
a little more, spaCy and its model about 2 s, one after the other in one interpreter (imports
hold the interpreter's lock, so a thread does not help). Started first, :class:`EncoderProcess`
loads the encoder in its children while this process loads spaCy and parses the stories;
the clustering sends the texts as soon as they are parsed, builds its other features while
they are encoded, and the embeddings come back through a pipe. The encoder, its files' check
and its vectors are those of :class:`~agents.story_learning.sentence_vectors.SentenceEncoder`,
unchanged. Their threads of torch sleep as soon as a batch's matrix products are done
(OpenMP's passive wait policy, unless the environment sets one): by default they spin for a
while, waiting for more work, on the core this process needs. Each child sets the policy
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
    BATCH_SIZE,
    EXTRA_MISSING,
    EXTRA_MODULES,
    SentenceEncoder,
    batch_rows,
    encoding_batches,
    without_encoder_warning,
)
from agents.story_learning.worker_process import ClosedOnExit, WorkerProcess

__all__ = ["WORKERS", "EncoderProcess", "start_sentence_encoder"]


WORKERS = 2
"""Processes the encoder runs in, each with its share of the cores (at least one)."""


class EncoderProcess(ClosedOnExit):
    """:class:`~agents.story_learning.sentence_vectors.SentenceEncoder` in :data:`WORKERS`
    child processes (each a :class:`~agents.story_learning.worker_process.WorkerProcess`),
    started (and loading the model) at construction. The texts of a request are cut into the
    batches the encoder itself would make
    (:func:`~agents.story_learning.sentence_vectors.encoding_batches`), dealt to the
    processes in turn: each batch is encoded as one encoder would encode it (a test checks
    the vectors are the same, bit for bit), and the processes, a share of the cores each,
    need not wait for each other as one process's threads do after every matrix product
    (``benchmarks/distinct_scale.py`` times the whole command). ``encode`` waits for them
    (``submit`` sends the texts and waits later); ``close`` ends them (also a context
    manager)."""

    name = "minilm"

    def __init__(self, workers: int = WORKERS) -> None:
        threads = max(1, (os.cpu_count() or 1) // workers)
        self._workers = tuple(
            WorkerProcess(_load_encoder, "the sentence encoder",
                          os.environ.get("OMP_WAIT_POLICY", "PASSIVE"), threads)
            for _ in range(workers))
        self._batch_size = BATCH_SIZE

    def encode(self, texts: Sequence[str]) -> np.ndarray:
        """Unit vectors, one row per text (as ``SentenceEncoder.encode``)."""
        return self.submit(texts)()

    def submit(self, texts: Sequence[str]) -> Callable[[], np.ndarray]:
        """Send ``texts`` now and return the function that waits for their vectors: the
        children encode while this process does other work."""
        texts = list(texts)
        plan = encoding_batches(texts, self._batch_size)
        dealt = [list(range(k, len(plan), len(self._workers)))
                 for k in range(len(self._workers))]
        answers = [worker.submit(_encode, [[texts[i] for i in plan[b]] for b in batches])
                   for worker, batches in zip(self._workers, dealt, strict=True)]

        def vectors() -> np.ndarray:
            rows: list[np.ndarray | None] = [None] * len(plan)
            for answer, batches in zip(answers, dealt, strict=True):
                kind, value = answer()
                if kind == "unloaded":  # as load_sentence_encoder: warn, go on without it
                    warnings.warn(without_encoder_warning(value), stacklevel=3)
                    return np.zeros((len(texts), 0))
                for b, batch_vectors in zip(batches, value, strict=True):
                    rows[b] = batch_vectors
            return batch_rows(len(texts), plan, rows)

        return vectors

    def close(self) -> None:
        for worker in self._workers:
            worker.close()


@functools.cache
def _loaded_encoder() -> SentenceEncoder | str:
    """The child's encoder, loaded once for all its requests; or why it could not load."""
    encoder = SentenceEncoder()
    try:
        encoder.model  # noqa: B018 -- load now
    except ValueError as error:  # the extra, or a file that is not the pinned one
        return str(error)
    return encoder


def _load_encoder(wait_policy: str, threads: int) -> None:
    """The child's start: the policy OpenMP reads when torch loads it, then the encoder, and
    the threads torch may use."""
    os.environ["OMP_WAIT_POLICY"] = wait_policy
    if not isinstance(_loaded_encoder(), str):
        # the embed extra, loaded by the encoder just now
        import torch

        torch.set_num_threads(threads)


def _encode(batches: list[list[str]]) -> tuple[str, list[np.ndarray] | str]:
    """In the child: ("vectors", each batch's vectors), or ("unloaded", why not)."""
    encoder = _loaded_encoder()
    if isinstance(encoder, str):
        return "unloaded", encoder
    return "vectors", encoder.encode_batches(batches)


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

