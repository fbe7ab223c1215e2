"""A child process that loads its libraries once and answers requests, so that slow work
runs beside this process.

:class:`WorkerProcess` is a :class:`~concurrent.futures.ProcessPoolExecutor` of one process,
started at construction: the child runs ``prepare`` (importing what its answers need) while
this process goes on, then each ``submit(function, *args)`` is run there and returns the
function that waits for its answer. An exception in the child comes back as a
:class:`RuntimeError` naming it (the child's own traceback as its cause), and a child that
died, or whose ``prepare`` failed, as a :class:`RuntimeError` saying it ended, not as a hang.

The child is forked from the ``forkserver`` context's server, never from this process: this
process may hold threads (torch's, Dask's) that a fork would copy half-way, and the server
is a small interpreter with none. Against ``spawn`` it is measured: a child that had imported
torch ended in 0.28 to 0.51 s under ``spawn`` (its interpreter unloads every library on the
way out, and this process waits for it) and in 0.013 s under ``forkserver`` (its children
leave with ``os._exit``), while the first answer of a child that imports nothing came after
0.073 s under ``spawn`` and 0.081 s under ``forkserver`` (the server is started once per
process; median of three fresh interpreters, load average 1.5 to 2 on two cores).
"""

from __future__ import annotations

import functools
import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Self

__all__ = ["ClosedOnExit", "WorkerProcess"]


class ClosedOnExit:
    """A context manager whose ``close`` runs on leaving the ``with`` block."""

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()


class WorkerProcess(ClosedOnExit):
    """A child process running ``prepare(*args)`` from construction on; ``what`` names it in
    errors ("the sentence encoder"). ``prepare`` and every function submitted must be
    importable by name (a module's function), as :mod:`pickle` sends them. ``close`` ends it
    (also a context manager)."""

    def __init__(self, prepare: Callable[..., object], what: str, *args: object) -> None:
        self.what = what
        self._pool: ProcessPoolExecutor | None = ProcessPoolExecutor(
            max_workers=1, mp_context=multiprocessing.get_context("forkserver"),
            initializer=prepare, initargs=args)
        # The pool starts its process at the first request: this one starts it now.
        self._started = self._pool.submit(os.getpid)

    @property
    def pid(self) -> int:
        """The child's process id (waits for it to have prepared)."""
        return self._answer(self._started)

    def submit(self, function: Callable[..., object], *args: object) -> Callable[[], object]:
        """Send ``function(*args)`` to the child now; return the function that waits for its
        value (the same value each time it is called). Requests are answered in order."""
        if self._pool is None:
            raise ValueError(f"{self.what}'s process has been closed")
        try:
            future = self._pool.submit(function, *args)
        except BrokenProcessPool as error:
            raise self._ended() from error
        return functools.partial(self._answer, future)

    def _answer(self, future: Future) -> object:
        error = future.exception()  # waits for it
        if isinstance(error, BrokenProcessPool):
            raise self._ended() from error
        if error is not None:
            raise RuntimeError(f"{self.what} failed: {type(error).__name__}: {error}") \
                from error
        return future.result()

    def _ended(self) -> RuntimeError:
        return RuntimeError(f"{self.what}'s process ended; see its error above")

    def close(self) -> None:
        """End the child once its current request is answered; the rest are dropped."""
        if self._pool is None:
            return
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None
