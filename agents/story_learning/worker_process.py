"""A child interpreter that answers requests, so that slow work runs beside this process.

:class:`WorkerProcess` starts ``python -c`` running a module's ``main``, which calls
:func:`serve` with what loads its libraries and answers; ``submit`` sends a request and returns the function that
waits for its answer. The two talk through the child's standard input and output, one
pickled request or reply at a time; the child's own prints go to standard error. An
exception in the child comes back as a :class:`RuntimeError` naming it, and a child that
died (or never started) as a :class:`RuntimeError` with its exit code, not as a hang.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import subprocess
import sys
from collections.abc import Callable
from typing import Self

__all__ = ["ClosedOnExit", "WorkerProcess", "serve"]


class ClosedOnExit:
    """A context manager whose ``close`` runs on leaving the ``with`` block."""

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()


class WorkerProcess(ClosedOnExit):
    """The child ``main()`` of ``module``, started at construction; ``what`` names it in
    errors ("the sentence encoder"). ``env``: variables added to this process's for it.
    ``close`` ends it (also a context manager)."""

    def __init__(self, module: str, what: str, env: dict[str, str] | None = None) -> None:
        self.what = what
        # The child imports from this process's own path, in its order: the same code (a
        # checkout, or the installed package) whoever started this one and from where.
        start = (f"import sys; sys.path[:] = {list(sys.path)!r}; "
                 f"from {module} import main; main()")
        self._process: subprocess.Popen | None = subprocess.Popen(
            [sys.executable, "-c", start], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            env={**os.environ, **(env or {})})
        self._pending = False

    def submit(self, request: object) -> Callable[[], object]:
        """Send ``request`` now; return the function that waits for the child's answer. One
        request at a time: the next is sent once this one is answered."""
        if self._process is None:
            raise ValueError(f"{self.what}'s process has been closed")
        if self._pending:
            raise ValueError(f"{self.what}'s process has a request unanswered")
        try:
            pickle.dump(request, self._process.stdin)
            self._process.stdin.flush()
        except OSError as error:
            raise self._ended() from error
        self._pending = True
        return self._answer

    def _answer(self) -> object:
        if not self._pending or self._process is None:
            raise ValueError(f"{self.what}'s process has no request to answer")
        try:
            kind, value = pickle.load(self._process.stdout)
        except (EOFError, OSError) as error:
            raise self._ended() from error
        finally:
            self._pending = False
        if kind == "error":
            raise RuntimeError(f"{self.what} failed: {value}")
        return value

    def _ended(self) -> RuntimeError:
        try:  # its pipes close a moment before its exit code can be read
            code = self._process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            code = None
        return RuntimeError(f"{self.what}'s process ended (exit code {code}); see its "
                            "error above")

    def close(self) -> None:
        if self._process is None:
            return
        # It holds nothing to save, and a clean exit would unload its libraries for a
        # second or two.
        self._process.kill()
        self._process.wait()
        for stream in (self._process.stdin, self._process.stdout):
            with contextlib.suppress(OSError):
                stream.close()
        self._process = None


def serve(prepare: Callable[[], Callable[[object], object]]) -> None:
    """The child's loop: ``prepare()`` loads what the answers need and returns the function
    that answers a request; each pickled request on standard input is answered with it until
    the input closes (an exception is sent back as its type and message)."""
    replies = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # a library's print stays off the replies
    requests = sys.stdin.buffer
    answer = prepare()
    while True:
        try:
            request = pickle.load(requests)
        except EOFError:
            return
        try:
            reply: tuple = ("value", answer(request))
        except Exception as error:  # noqa: BLE001 (it is the parent's to raise)
            reply = ("error", f"{type(error).__name__}: {error}")
        pickle.dump(reply, replies)
        replies.flush()
