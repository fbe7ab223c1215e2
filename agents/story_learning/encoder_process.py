"""The sentence encoder loaded in a process of its own, while this one parses.

A one-shot command (``quixote stories learn``, ``stories evaluate``) pays for the encoder's
libraries before its first sentence: importing transformers and torch takes about 4 s, spaCy
and its model about 3 s more, one after the other in one
interpreter (imports hold the interpreter's lock, so a thread does not help). Started first,
:class:`EncoderProcess` loads the encoder on the other core while this process loads spaCy and
parses the stories; the embeddings come back through a pipe when the clustering asks for
them. The encoder, its files' check and its vectors are those of
:class:`~agents.story_learning.sentence_vectors.SentenceEncoder`, unchanged.

A server, which keeps the encoder loaded between requests, loads it in its own process
instead (:func:`~agents.story_learning.sentence_vectors.load_sentence_encoder`).
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import pickle
import subprocess
import sys
import warnings
from collections.abc import Sequence

import numpy as np

from agents.story_learning.sentence_vectors import (
    ENCODER_PACKAGE,
    EXTRA_MISSING,
    SentenceEncoder,
    without_encoder_warning,
)

__all__ = ["EncoderProcess", "main", "start_sentence_encoder"]


class EncoderProcess:
    """:class:`~agents.story_learning.sentence_vectors.SentenceEncoder` in a child process
    (:func:`main` of this module in a new interpreter), started (and loading the model) at
    construction. ``encode`` waits for it; ``close`` ends it (also a context manager).

    The two talk through the child's standard input and output, one pickled request or reply
    at a time; the child's own prints go to standard error."""

    name = "minilm"

    def __init__(self) -> None:
        # The child imports from this process's own path, in its order: the same code (a
        # checkout, or the installed package) whoever started this one and from where.
        start = (f"import sys; sys.path[:] = {list(sys.path)!r}; "
                 f"from {__name__} import main; main()")
        self._process: subprocess.Popen | None = subprocess.Popen(
            [sys.executable, "-c", start], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            env={**os.environ, "HF_HUB_OFFLINE": "1"})

    def encode(self, texts: Sequence[str]) -> np.ndarray:
        """Unit vectors, one row per text (as ``SentenceEncoder.encode``)."""
        if self._process is None:
            raise ValueError("the sentence encoder's process has been closed")
        try:
            pickle.dump(list(texts), self._process.stdin)
            self._process.stdin.flush()
            kind, value = pickle.load(self._process.stdout)
        except (EOFError, OSError) as error:
            raise RuntimeError(f"the sentence encoder's process ended (exit code "
                               f"{self._process.poll()}); see its error above") from error
        if kind == "unloaded":  # as load_sentence_encoder: warn, go on without it
            warnings.warn(without_encoder_warning(value), stacklevel=2)
            return np.zeros((len(texts), 0))
        if kind == "error":
            raise RuntimeError(f"the sentence encoder failed: {value}")
        return value

    def close(self) -> None:
        if self._process is None:
            return
        # It holds nothing to save, and a clean exit would unload torch for a second or two.
        self._process.kill()
        self._process.wait()
        for stream in (self._process.stdin, self._process.stdout):
            with contextlib.suppress(OSError):
                stream.close()
        self._process = None

    def __enter__(self) -> EncoderProcess:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()


def main() -> None:
    """The child: load the encoder, then answer each pickled list of texts on standard input
    until it closes."""
    replies = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # a library's print stays off the replies
    requests = sys.stdin.buffer
    encoder: SentenceEncoder | None = SentenceEncoder()
    try:
        encoder.model  # noqa: B018 -- load now, while the parent parses
    except ValueError as error:  # the extra, or a file that is not the pinned one
        encoder, unloaded = None, str(error)
    while True:
        try:
            texts = pickle.load(requests)
        except EOFError:
            return
        if encoder is None:
            reply: tuple = ("unloaded", unloaded)
        else:
            try:
                reply = ("vectors", encoder.encode(texts))
            except Exception as error:  # noqa: BLE001 (it is the parent's to raise)
                reply = ("error", f"{type(error).__name__}: {error}")
        pickle.dump(reply, replies)
        replies.flush()


def start_sentence_encoder(name: str = "minilm") -> EncoderProcess | None:
    """An :class:`EncoderProcess` loading ``minilm`` now, or None for ``none`` and (with the
    same warning as :func:`~agents.story_learning.sentence_vectors.load_sentence_encoder`)
    when the ``embed`` extra is not installed."""
    if name == "none":
        return None
    if name != "minilm":
        raise ValueError(f"unknown sentence encoder {name!r}; expected minilm or none")
    if not all(importlib.util.find_spec(module) is not None
               for module in ("transformers", "torch", ENCODER_PACKAGE)):
        warnings.warn(without_encoder_warning(EXTRA_MISSING), stacklevel=2)
        return None
    return EncoderProcess()


if __name__ == "__main__":
    main()
