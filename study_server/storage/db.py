"""Database engines and durable transactions (the schema, its creation and versions:
:mod:`study_server.storage.schema`).

SQLite is opened in WAL mode with foreign keys on, a busy timeout and ``synchronous=FULL``
(every commit reaches the disk before it returns), and every writing transaction starts
with ``BEGIN IMMEDIATE``: it takes the write lock at once, so what it reads cannot change
before it writes, and two writers never deadlock. PostgreSQL runs the same code through
SQLAlchemy; there, what must not change under a transaction is locked explicitly
(``SELECT ... FOR UPDATE``).
"""

from __future__ import annotations

import os
import threading

try:
    import fcntl
except ImportError:  # not on Windows
    fcntl = None
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from datetime import UTC, datetime, timedelta
from pathlib import Path

from sqlalchemy import Connection, Engine, create_engine, event
from sqlalchemy.engine import make_url

__all__ = [
    "DATABASE_FILE_MODE",
    "SQLITE_PRAGMAS",
    "check_sqlite_folder",
    "create_study_engine",
    "elapsed_seconds",
    "now_iso",
    "read_transaction",
    "sqlite_url",
    "write_transaction",
]

SQLITE_PRAGMAS = (
    "PRAGMA journal_mode=WAL",
    "PRAGMA foreign_keys=ON",
    "PRAGMA busy_timeout=20000",
    "PRAGMA synchronous=FULL",
)
"""Run on every new SQLite connection."""
DATABASE_FILE_MODE = 0o600
"""Permissions of a new SQLite file (its WAL and shared-memory files inherit them)."""
_WRITE_OPTION = "quixote_write"
_TIME_FORMAT = "%Y-%m-%dT%H:%M:%S.%fZ"


def now_iso(offset_seconds: float = 0.0) -> str:
    """The current UTC time (plus an offset) as the schema's ISO 8601 text."""
    moment = datetime.now(UTC) + timedelta(seconds=offset_seconds)
    return moment.strftime(_TIME_FORMAT)


def elapsed_seconds(since: str, now: str) -> float:
    """Seconds between two of the schema's ISO 8601 UTC times."""
    start = datetime.strptime(since, _TIME_FORMAT).replace(tzinfo=UTC)
    end = datetime.strptime(now, _TIME_FORMAT).replace(tzinfo=UTC)
    return (end - start).total_seconds()


def sqlite_url(path: str | Path) -> str:
    """An SQLAlchemy URL for an SQLite file."""
    return f"sqlite:///{Path(path).resolve()}"


def check_sqlite_folder(url: str) -> None:
    """``ValueError`` naming the folder when ``url`` is an SQLite file in a folder that does
    not exist (the server makes the file, never the folders above it); nothing is made."""
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite" or parsed.database in (None, "", ":memory:"):
        return
    folder = Path(parsed.database).parent
    if not folder.is_dir():
        raise ValueError(f"database {parsed.render_as_string(hide_password=True)} cannot be "
                         f"made: its folder {folder} does not exist (create it first)")


def create_study_engine(url: str, pool_size: int = 16) -> Engine:
    """An engine for ``url`` (SQLite or PostgreSQL), configured for durable answers."""
    if not isinstance(url, str) or not url:
        raise ValueError(f"database URL {url!r} is not valid; expected an SQLAlchemy URL")
    backend = make_url(url).get_backend_name()
    if backend == "sqlite":
        if make_url(url).database in (None, "", ":memory:"):
            raise ValueError(f"database URL {url!r} is in memory; expected an SQLite file, "
                             "which every server thread and process can share")
        check_sqlite_folder(url)
        _create_private(Path(make_url(url).database))
        engine = create_engine(url, pool_size=pool_size, max_overflow=pool_size,
                               connect_args={"check_same_thread": False, "timeout": 20})

        @event.listens_for(engine, "connect")
        def _configure(dbapi_connection, _record) -> None:
            dbapi_connection.isolation_level = None  # transactions are begun below
            cursor = dbapi_connection.cursor()
            for pragma in SQLITE_PRAGMAS:
                cursor.execute(pragma)
            cursor.close()

        # SQLite's busy handler sleeps in steps of up to 100 ms while another connection
        # writes, so threads of this process queue on a lock instead (woken at once), and
        # processes on a lock file beside the database; the busy timeout remains the last
        # arbiter. Both are released when the connection goes back to the pool, after its
        # commit or rollback.
        write_lock = threading.Lock()
        between_processes = _ProcessWriteLock(Path(make_url(url).database))

        @event.listens_for(engine, "begin")
        def _begin(connection) -> None:
            # On the driver's connection: through SQLAlchemy a BEGIN costs as much as a
            # play's step's own statements.
            driver = connection.connection.dbapi_connection
            if not connection.get_execution_options().get(_WRITE_OPTION, False):
                driver.execute("BEGIN")
                return
            write_lock.acquire()
            try:
                between_processes.acquire()
            except BaseException:
                write_lock.release()
                raise
            connection.info[_WRITE_OPTION] = True
            driver.execute("BEGIN IMMEDIATE")

        @event.listens_for(engine, "checkin")
        def _checkin(_dbapi_connection, record) -> None:
            if record.info.pop(_WRITE_OPTION, False):
                between_processes.release()
                write_lock.release()

        return engine
    if backend == "postgresql":
        return create_engine(url, pool_size=pool_size, max_overflow=pool_size,
                             pool_pre_ping=True)
    raise ValueError(f"database URL {url!r} names {backend!r}; expected sqlite or postgresql")


def _create_private(path: Path) -> None:
    """Create the SQLite file readable by its owner only (answers are personal data)."""
    with suppress(FileExistsError):
        os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, DATABASE_FILE_MODE))


class _ProcessWriteLock:
    """An advisory lock file beside an SQLite database, held by a process's writer: several
    server processes on one file then queue on the operating system's lock (woken the moment
    it is free) rather than in SQLite's busy handler (which sleeps up to 100 ms at a time).
    Where there is no ``fcntl`` (Windows), SQLite's busy timeout alone arbitrates."""

    def __init__(self, database: Path) -> None:
        self.path = database.with_name(database.name + "-writer.lock")
        self._fd: int | None = None

    def acquire(self) -> None:
        if fcntl is None:
            return
        if self._fd is None:  # opened at the first write, by the thread holding write_lock
            self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, DATABASE_FILE_MODE)
        fcntl.flock(self._fd, fcntl.LOCK_EX)

    def release(self) -> None:
        if fcntl is not None and self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)


@contextmanager
def write_transaction(engine: Engine) -> Iterator[Connection]:
    """A transaction that may write; committed (durably) when the block ends without error."""
    with engine.connect() as connection:
        connection = connection.execution_options(**{_WRITE_OPTION: True})
        with connection.begin():
            yield connection


@contextmanager
def read_transaction(engine: Engine) -> Iterator[Connection]:
    """A read-only transaction: one consistent snapshot."""
    with engine.connect() as connection, connection.begin():
        yield connection
