"""Database engines, the schema's creation and versioning, and durable transactions.

SQLite is opened in WAL mode with foreign keys on, a busy timeout and ``synchronous=FULL``
(every commit reaches the disk before it returns), and every writing transaction starts
with ``BEGIN IMMEDIATE``: it takes the write lock at once, so what it reads cannot change
before it writes, and two writers never deadlock. PostgreSQL runs the same code through
SQLAlchemy; there, what must not change under a transaction is locked explicitly
(``SELECT ... FOR UPDATE``).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime, timedelta
from pathlib import Path

from sqlalchemy import Connection, Engine, create_engine, event, func, select, text
from sqlalchemy.engine import make_url

from study_server.schema import (
    SCHEMA_VERSION,
    answers_export_query,
    assignment_lock,
    metadata,
    schema_version,
    workbench_tables,
)

__all__ = [
    "MIGRATIONS",
    "SQLITE_PRAGMAS",
    "create_study_engine",
    "init_db",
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
MIGRATIONS: dict[int, Callable[[Connection], None]] = {
    5: lambda connection: metadata.create_all(connection, tables=workbench_tables),
}
"""``{version: step}``: the step that takes a database from ``version - 1`` to ``version``
(5: the workbench's tables, added only)."""
_INIT_LOCK_ID = 5_150_001
_WRITE_OPTION = "quixote_write"


def now_iso(offset_seconds: float = 0.0) -> str:
    """The current UTC time (plus an offset) as the schema's ISO 8601 text."""
    moment = datetime.now(UTC) + timedelta(seconds=offset_seconds)
    return moment.strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def sqlite_url(path: str | Path) -> str:
    """An SQLAlchemy URL for an SQLite file."""
    return f"sqlite:///{Path(path).resolve()}"


def create_study_engine(url: str, pool_size: int = 16) -> Engine:
    """An engine for ``url`` (SQLite or PostgreSQL), configured for durable answers."""
    if not isinstance(url, str) or not url:
        raise ValueError(f"database URL {url!r} is not valid; expected an SQLAlchemy URL")
    backend = make_url(url).get_backend_name()
    if backend == "sqlite":
        if make_url(url).database in (None, "", ":memory:"):
            raise ValueError(f"database URL {url!r} is in memory; expected an SQLite file, "
                             "which every server thread and process can share")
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
        # writes, so threads of this process queue on a lock instead (woken at once); the
        # busy timeout still arbitrates between processes. Released when the connection
        # goes back to the pool, after its commit or rollback.
        write_lock = threading.Lock()

        @event.listens_for(engine, "begin")
        def _begin(connection) -> None:
            if not connection.get_execution_options().get(_WRITE_OPTION, False):
                connection.exec_driver_sql("BEGIN")
                return
            write_lock.acquire()
            connection.info[_WRITE_OPTION] = True
            connection.exec_driver_sql("BEGIN IMMEDIATE")

        @event.listens_for(engine, "checkin")
        def _checkin(_dbapi_connection, record) -> None:
            if record.info.pop(_WRITE_OPTION, False):
                write_lock.release()

        return engine
    if backend == "postgresql":
        return create_engine(url, pool_size=pool_size, max_overflow=pool_size,
                             pool_pre_ping=True)
    raise ValueError(f"database URL {url!r} names {backend!r}; expected sqlite or postgresql")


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


def init_db(engine: Engine) -> int:
    """Create or migrate the schema (safe when several servers start at once).

    Returns the schema version. A database newer than this code is refused.
    """
    with write_transaction(engine) as connection:
        if connection.dialect.name == "postgresql":
            connection.execute(text("SELECT pg_advisory_xact_lock(:id)"), {"id": _INIT_LOCK_ID})
        metadata.create_all(connection)
        current = connection.scalar(select(func.max(schema_version.c.version)))
        if current is None:
            connection.execute(schema_version.insert().values(
                version=SCHEMA_VERSION, applied_at=now_iso()))
        elif current > SCHEMA_VERSION:
            raise ValueError(f"database schema version {current} is newer than this "
                             f"server's {SCHEMA_VERSION}; expected at most {SCHEMA_VERSION}")
        else:
            for version in range(current + 1, SCHEMA_VERSION + 1):
                MIGRATIONS[version](connection)
                connection.execute(schema_version.insert().values(
                    version=version, applied_at=now_iso()))
        if connection.scalar(select(func.count()).select_from(assignment_lock)) == 0:
            connection.execute(assignment_lock.insert().values(name="assignment"))
        # Rebuilt at every start, so the view always has this code's answer columns.
        query = answers_export_query().compile(dialect=connection.dialect)
        connection.exec_driver_sql("DROP VIEW IF EXISTS answers_export")
        connection.exec_driver_sql(f"CREATE VIEW answers_export AS {query}")
    return SCHEMA_VERSION
