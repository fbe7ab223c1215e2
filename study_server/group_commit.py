"""Group commit: the write transactions of many request threads, committed together.

A database accepts one writer at a time, so under load request threads queue for the write
lock, and each of them pays for a whole transaction (``BEGIN``, the commit's flush to disk)
for a few small statements. :class:`GroupCommit` gives a process one writer thread instead:
a request hands it its work (a function of a connection) and waits; the writer takes every
piece of work waiting, runs each in its own savepoint inside one write transaction, commits
once, and only then answers each request with its own result or its own error. (The
savepoints are issued on the driver's cursor: SQLAlchemy's ``begin_nested`` cost more than
a play's step's own statements.) So:

- nothing is acknowledged before the commit that stores it (a failed commit fails every
  request of the batch, and none of them was acknowledged);
- a piece of work that raises is rolled back to its savepoint and raises in its own
  request only; the others of the batch are committed;
- the pieces of one batch run one after another in the order they arrived, each seeing
  what the earlier ones wrote, exactly as if each had been a transaction of its own;
- a piece of work that the database refuses for a lock conflict (on PostgreSQL, two
  servers' batches may lock the same sessions in opposite orders: a statement waits at
  most :data:`LOCK_TIMEOUT_MS` for a row) runs again at the head of the next batch, after
  this batch's commit released its locks (at most :data:`MAX_RETRIES` times); its request
  waits meanwhile.

With no load a batch is one piece of work, and the cost is one hand-over between threads.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from concurrent.futures import Future
from typing import TypeVar

from sqlalchemy import Connection, Engine
from sqlalchemy.exc import DBAPIError

from study_server.db import write_transaction
from study_server.driver_statements import driver_savepoint

__all__ = ["IDLE_SECONDS", "LOCK_TIMEOUT_MS", "MAX_BATCH", "MAX_RETRIES", "GroupCommit"]

T = TypeVar("T")

MAX_BATCH = 64
"""Most pieces of work committed in one transaction."""
IDLE_SECONDS = 5.0
"""How long the writer thread waits for work before it ends."""
MAX_RETRIES = 5
"""Most times a piece of work refused by a lock conflict runs again, in the next batch."""
LOCK_TIMEOUT_MS = 100
"""On PostgreSQL, how long a batch's statement waits for a row another server's batch holds
before it gives up (and its work runs again in the next batch): a deadlock between two
servers is then broken this soon, rather than after PostgreSQL's ``deadlock_timeout``
(a second, and only a superuser may lower it)."""
_LOCK_CONFLICTS = frozenset({"40P01", "40001", "55P03"})
"""PostgreSQL's SQLSTATEs of a deadlock's victim, a serialization failure and a lock
timeout."""
_SAVEPOINT = "group_commit_work"


class GroupCommit:
    """One writer thread for ``engine`` that commits queued work in batches.

    The thread starts with the first piece of work (nothing runs at construction), ends
    after ``idle_seconds`` without work (so an unused instance holds no thread) and starts
    again with the next. It is a daemon: what was acknowledged is committed, and work still
    queued when the process ends was never acknowledged.
    """

    def __init__(self, engine: Engine, max_batch: int = MAX_BATCH,
                 idle_seconds: float = IDLE_SECONDS) -> None:
        if isinstance(max_batch, bool) or not isinstance(max_batch, int) or max_batch < 1:
            raise ValueError(f"max_batch {max_batch!r} is not valid; expected an int >= 1")
        if not isinstance(idle_seconds, int | float) or not idle_seconds > 0:
            raise ValueError(f"idle_seconds {idle_seconds!r} is not valid; expected a "
                             "number > 0")
        self.engine = engine
        self.max_batch = max_batch
        self.idle_seconds = idle_seconds
        self._queue: queue.SimpleQueue[tuple[Callable[[Connection], object], Future]] = (
            queue.SimpleQueue())
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None

    def run(self, work: Callable[[Connection], T]) -> T:
        """Run ``work(connection)`` in a write transaction; return its result once committed.

        An exception raised by ``work`` (or by the commit) is raised here.
        """
        future: Future = Future()
        self._queue.put((work, future))  # queued first: a writer ending now still sees it
        with self._lock:
            if self._thread is None:
                self._thread = threading.Thread(target=self._write_until_idle, daemon=True,
                                                name="group-commit")
                self._thread.start()
        return future.result()

    def _write_until_idle(self) -> None:
        again: list[tuple[Callable[[Connection], object], Future]] = []
        attempts: dict[Future, int] = {}
        while True:
            if again:
                batch, again = again, []
            else:
                try:
                    batch = [self._queue.get(timeout=self.idle_seconds)]
                except queue.Empty:
                    with self._lock:
                        if self._queue.empty():
                            self._thread = None
                            return
                    continue
            while len(batch) < self.max_batch:
                try:
                    batch.append(self._queue.get_nowait())
                except queue.Empty:
                    break
            again = self._write(batch, attempts)

    def _write(self, batch: list[tuple[Callable[[Connection], object], Future]],
               attempts: dict[Future, int]) -> list[tuple[Callable[[Connection], object],
                                                          Future]]:
        """Commit ``batch``; answer each request, except those whose work was refused by a
        lock conflict (returned, to run again first in the next batch, once this one's
        locks are released)."""
        outcomes: list[tuple[Future, object, BaseException | None]] = []
        again = []
        try:
            with write_transaction(self.engine) as connection:
                if connection.dialect.name == "postgresql":
                    cursor = connection.connection.dbapi_connection.cursor()
                    cursor.execute(f"SET LOCAL lock_timeout = {LOCK_TIMEOUT_MS}")
                    cursor.close()
                for work, future in batch:
                    driver_savepoint(connection, _SAVEPOINT, "begin")
                    try:
                        result = work(connection)
                    except Exception as error:  # noqa: BLE001 (it is the request's to raise)
                        driver_savepoint(connection, _SAVEPOINT, "rollback")
                        outcomes.append((future, None, error))
                    else:
                        driver_savepoint(connection, _SAVEPOINT, "release")
                        outcomes.append((future, result, None))
        except BaseException as error:  # noqa: BLE001 (the commit failed: nothing is stored)
            for _, future in batch:
                attempts.pop(future, None)
                future.set_exception(error)
            return []
        for (work, _), (future, result, error) in zip(batch, outcomes, strict=True):
            if error is None:
                attempts.pop(future, None)
                future.set_result(result)
            elif _lock_conflict(error) and attempts.get(future, 0) < MAX_RETRIES:
                attempts[future] = attempts.get(future, 0) + 1
                again.append((work, future))
            else:
                attempts.pop(future, None)
                future.set_exception(error)
        return again


def _lock_conflict(error: BaseException) -> bool:
    """Whether ``error`` is a database's refusal that a later transaction would not meet:
    the victim of a deadlock (two servers' batches locking the same rows in opposite
    orders), a serialization failure, or a lock wait over :data:`LOCK_TIMEOUT_MS`."""
    return (isinstance(error, DBAPIError)
            and getattr(error.orig, "sqlstate", None) in _LOCK_CONFLICTS)
