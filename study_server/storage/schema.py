"""The study's whole database schema, versioned: the journey's tables (:mod:`.tables`), each
registered phase's (its package's ``storage``) and the workbench's, on one
:data:`~study_server.storage.tables.metadata`, with the views they define.

The tables: ``schema_version``, ``assignment_lock``, ``sessions``, ``researcher_sessions``
(the researcher's logins); ``comparisons`` (one pair shown to one participant) and
``answers`` (at most one per comparison), the comparisons phase's; ``stories`` (one story
per session, its draft and its submitted sentences), the writing phase's; ``plays`` and
``play_steps`` (each acknowledged step of a play, once), the play phase's; and the
workbench's. The view ``answers_export`` (the comparisons phase's) has exactly the columns
of ``analysis.answers_schema`` and is what the analysis reads: ``SELECT * FROM
answers_export``.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module

from sqlalchemy import Connection, Engine, func, inspect, select, text
from sqlalchemy.schema import CreateIndex

from study_server.journey_states import PHASES
from study_server.storage.constraints import replace_unique_constraints
from study_server.storage.db import now_iso, write_transaction
from study_server.storage.tables import assignment_lock, metadata, schema_version, sessions
from study_server.workbench import storage as workbench_storage

__all__ = ["MIGRATIONS", "SCHEMA_VERSION", "VIEWS", "init_db", "metadata"]

SCHEMA_VERSION = 7
"""Bump with a migration in :data:`MIGRATIONS` whenever a table changes."""
_STORAGE = (*(import_module(f"study_server.phases.{name}.storage") for name in PHASES),
            workbench_storage)
"""Every module whose tables make the schema (each registers them on ``metadata``)."""
VIEWS: dict[str, Callable] = {name: query for module in _STORAGE
                              for name, query in getattr(module, "VIEWS", {}).items()}
"""``{view name: a function returning its query}``, rebuilt at every start."""
_VERSION_2_COLUMNS = (("sessions", "address_key"), ("comparisons", "first_server_seconds"),
                      ("comparisons", "second_server_seconds"), ("answers", "step_counter"))
_INIT_LOCK_ID = 5_150_001


def _add_columns(connection: Connection, columns) -> None:
    """``ALTER TABLE ... ADD COLUMN`` for nullable columns of the metadata that the table
    lacks (a column already there is left as it is)."""
    inspector = inspect(connection)
    for table_name, name in columns:
        table = metadata.tables[table_name]
        if name in {column["name"] for column in inspector.get_columns(table.name)}:
            continue
        column = table.c[name]
        kind = column.type.compile(dialect=connection.dialect)
        connection.exec_driver_sql(f"ALTER TABLE {table.name} ADD COLUMN {name} {kind}")


def _migrate_to_2(connection: Connection) -> None:
    """Server-measured playback, the per-address limit, the step counter setting."""
    _add_columns(connection, _VERSION_2_COLUMNS)
    for index in sessions.indexes:
        if index.name == "ix_sessions_address_created":
            connection.execute(CreateIndex(index, if_not_exists=True))


def _migrate_to_7(connection: Connection) -> None:
    """Prolific attempts: a PROLIFIC_PID may have several sessions, one per STUDY_ID and
    SESSION_ID, each its own participant (:mod:`study_server.services.joining`)."""
    replace_unique_constraints(connection, sessions, dropped=[["prolific_key"]])


def _add_tables(*names: str):
    """A migration step that creates the tables ``names`` where they are missing (tables
    only added: safe whatever version came before)."""
    def step(connection: Connection) -> None:
        metadata.create_all(connection, tables=[metadata.tables[name] for name in names])
    return step


MIGRATIONS: dict[int, Callable[[Connection], None]] = {
    2: _migrate_to_2,
    3: _add_tables("stories"),                # the writing phase
    4: _add_tables("plays", "play_steps"),    # the play phase
    5: _add_tables("workbench_projects", "workbench_versions", "workbench_jobs",
                   "published_agents"),       # the workbench
    6: _add_tables("researcher_sessions"),    # researcher logins kept on the server
    7: _migrate_to_7,                         # one session per Prolific attempt
}
"""``{version: step}``: the step that takes a database from ``version - 1`` to ``version``
(a version with no entry added nothing that ``create_all`` does not create); each checks
what it adds, so none depends on the number of the one before."""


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
                if version in MIGRATIONS:
                    MIGRATIONS[version](connection)
                connection.execute(schema_version.insert().values(
                    version=version, applied_at=now_iso()))
        if connection.scalar(select(func.count()).select_from(assignment_lock)) == 0:
            connection.execute(assignment_lock.insert().values(name="assignment"))
        # Rebuilt at every start, so each view always has this code's columns.
        for name, query in VIEWS.items():
            compiled = query().compile(dialect=connection.dialect)
            connection.exec_driver_sql(f"DROP VIEW IF EXISTS {name}")
            connection.exec_driver_sql(f"CREATE VIEW {name} AS {compiled}")
    return SCHEMA_VERSION
