"""Group commit: the write transactions of many request threads, committed together.

A database accepts one writer at a time, so under load request threads queue for the write
lock, and each of them pays for a whole transaction (``BEGIN``, the commit's flush to disk)
for a few small statements. :class:`GroupCommit` lets one request thread at a time write
for every request waiting: a request queues its work (a function of a connection); if no
thread is writing, it becomes the leader, takes the work waiting (its own first), runs each
piece in its own savepoint inside one write transaction, commits once, and only then
answers each request of the batch with its own result or its own error. If more work
arrived meanwhile, it wakes the request at the head of the queue to lead the next batch,
and goes back to its own request. So:

- nothing is acknowledged before the commit that stores it (a failed commit fails every
  request of the batch, and none of them was acknowledged);
- a piece of work that raises is rolled back to its savepoint and raises in its own
  request only; the others of the batch are committed (a batch of one piece, the rule
  without load, has no savepoint: the piece's error rolls back the whole transaction, which
  is the same, two statements fewer);
- the pieces of one batch run one after another in the order they arrived, each seeing
  what the earlier ones wrote, exactly as if each had been a transaction of its own;
- a piece of work that the database refuses for a lock conflict (on PostgreSQL, two
  servers' batches may lock the same sessions in opposite orders: a statement waits at
  most :data:`LOCK_TIMEOUT_MS` for a row) runs again at the head of the next batch, after
  this batch's commit released its locks and a random pause (at most :data:`MAX_RETRIES`
  times); its request waits meanwhile. The pause, drawn anew each time from a range that
  doubles with each retry, keeps two servers refused together from running again together
  and colliding once more, every time.

With no load a batch is the request's own work, written in its own thread: no hand-over.
(A dedicated writer thread cost two hand-overs a write, each a wake-up waiting for the
interpreter's lock and a core; under ``benchmarks/play.py`` its p99 was higher in each of
four paired runs.) A piece of work runs in whichever request thread leads its batch, so it
must use only the connection it is given, never its request's context. The savepoints are
issued on the driver's cursor: SQLAlchemy's ``begin_nested`` cost more than a play's
step's own statements.
"""

from __future__ import annotations

import random
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any, TypeVar

from sqlalchemy import Connection, Engine
from sqlalchemy.exc import DBAPIError

from study_server.storage.db import write_transaction
from study_server.storage.driver_statements import driver_savepoint

__all__ = ["LOCK_TIMEOUT_MS", "MAX_BATCH", "MAX_RETRIES", "RETRY_PAUSE_MS", "GroupCommit"]

T = TypeVar("T")

MAX_BATCH = 64
"""Most pieces of work committed in one transaction."""
MAX_RETRIES = 5
"""Most times a piece of work refused by a lock conflict runs again, in the next batch."""
LOCK_TIMEOUT_MS = 100
"""On PostgreSQL, how long a batch's statement waits for a row another server's batch holds
before it gives up (and its work runs again in the next batch): a deadlock between two
servers is then broken this soon, rather than after PostgreSQL's ``deadlock_timeout``
(a second, and only a superuser may lower it)."""
RETRY_PAUSE_MS = 20
"""Before a refused piece of work runs again for the n-th time, its batch's leader pauses
for a time drawn uniformly from 0 to ``RETRY_PAUSE_MS * 2 ** (n - 1)`` milliseconds."""
_LOCK_CONFLICTS = frozenset({"40P01", "40001", "55P03"})
"""PostgreSQL's SQLSTATEs of a deadlock's victim, a serialization failure and a lock
timeout."""
_SAVEPOINT = "group_commit_work"


class _Pending:
    """One request's work, and what became of it."""

    __slots__ = ("attempts", "done", "error", "lead", "result", "wake", "work")

    def __init__(self, work: Callable[[Connection], Any]) -> None:
        self.work = work
        self.wake = threading.Event()
        """Set once the work is committed or failed, or when this request is to lead."""
        self.lead = False
        self.done = False
        self.attempts = 0
        self.result: Any = None
        self.error: BaseException | None = None


class GroupCommit:
    """Batched write transactions on ``engine``, written by the requests' own threads.

    Nothing runs at construction and no thread is kept: the request that finds no batch
    being written writes one.
    """

    def __init__(self, engine: Engine, max_batch: int = MAX_BATCH) -> None:
        if isinstance(max_batch, bool) or not isinstance(max_batch, int) or max_batch < 1:
            raise ValueError(f"max_batch {max_batch!r} is not valid; expected an int >= 1")
        self.engine = engine
        self.max_batch = max_batch
        self._lock = threading.Lock()
        self._waiting: deque[_Pending] = deque()
        self._leading = False
        self._pauses = random.Random()

    @property
    def queued(self) -> int:
        """Pieces of work waiting for a batch (not those of the batch being written)."""
        with self._lock:
            return len(self._waiting)

    def run(self, work: Callable[[Connection], T]) -> T:
        """Run ``work(connection)`` in a write transaction; return its result once committed.

        An exception raised by ``work`` (or by the commit) is raised here.
        """
        pending = _Pending(work)
        with self._lock:
            self._waiting.append(pending)
            pending.lead = not self._leading
            self._leading = True
        if not pending.lead:
            pending.wake.wait()  # answered, or woken to lead
        if pending.lead:
            self._lead(pending)
        if pending.error is not None:
            raise pending.error
        return pending.result

    def _lead(self, own: _Pending) -> None:
        """Write batches from the head of the queue (where ``own`` is) until ``own`` is
        answered; then pass the lead to the request at the head, if any."""
        try:
            while not own.done:
                with self._lock:
                    batch = [self._waiting.popleft()
                             for _ in range(min(self.max_batch, len(self._waiting)))]
                again = self._write(batch)
                if again:
                    retry = max(pending.attempts for pending in again)
                    time.sleep(self._pauses.uniform(0, RETRY_PAUSE_MS * 2 ** (retry - 1))
                               / 1000)
                    with self._lock:
                        self._waiting.extendleft(reversed(again))
        finally:
            with self._lock:
                if self._waiting:
                    successor = self._waiting[0]
                    successor.lead = True
                    successor.wake.set()
                else:
                    self._leading = False

    def _write(self, batch: list[_Pending]) -> list[_Pending]:
        """Commit ``batch``; answer each of its requests, except those whose work was
        refused by a lock conflict (returned, to run again first in the next batch, once
        this one's locks are released)."""
        outcomes: list[tuple[_Pending, Any, BaseException | None]] = []
        try:
            with write_transaction(self.engine) as connection:
                if connection.dialect.name == "postgresql":
                    cursor = connection.connection.dbapi_connection.cursor()
                    cursor.execute(f"SET LOCAL lock_timeout = {LOCK_TIMEOUT_MS}")
                    cursor.close()
                alone = len(batch) == 1
                for pending in batch:
                    if alone:  # no savepoint: its error rolls back what is its alone
                        outcomes.append((pending, pending.work(connection), None))
                        continue
                    driver_savepoint(connection, _SAVEPOINT, "begin")
                    try:
                        result = pending.work(connection)
                    except Exception as error:  # noqa: BLE001 (it is the request's to raise)
                        driver_savepoint(connection, _SAVEPOINT, "rollback")
                        outcomes.append((pending, None, error))
                    else:
                        driver_savepoint(connection, _SAVEPOINT, "release")
                        outcomes.append((pending, result, None))
        except BaseException as error:  # noqa: BLE001 (the commit failed: nothing is stored)
            outcomes = [(pending, None, error) for pending in batch]
        again = []
        for pending, result, error in outcomes:
            if (error is not None and pending.attempts < MAX_RETRIES
                    and _lock_conflict(error)):
                pending.attempts += 1
                again.append(pending)
                continue
            pending.result, pending.error, pending.done = result, error, True
            pending.wake.set()
        return again


def _lock_conflict(error: BaseException) -> bool:
    """Whether ``error`` is a database's refusal that a later transaction would not meet:
    the victim of a deadlock (two servers' batches locking the same rows in opposite
    orders), a serialization failure, or a lock wait over :data:`LOCK_TIMEOUT_MS`."""
    return (isinstance(error, DBAPIError)
            and getattr(error.orig, "sqlstate", None) in _LOCK_CONFLICTS)
