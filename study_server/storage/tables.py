"""The journey's own tables, in SQLAlchemy Core metadata (no dialect's SQL), on the
:data:`metadata` every table of the study shares.

``schema_version`` (one row per applied version), ``assignment_lock`` (the row a balanced
assignment locks on PostgreSQL), ``sessions`` (one participant's journey; its states:
:mod:`study_server.journey_states`) and ``researcher_sessions`` (one researcher login:
:mod:`study_server.services.researcher_sessions`). Each phase's tables are in its package's
``storage`` and the workbench's in :mod:`study_server.workbench.storage`; :mod:`.schema`
gathers them.

Times are ISO 8601 UTC text (``2024-05-01T12:00:00.000000Z``): it sorts as time does and
reads back the same on every database.
"""

from __future__ import annotations

from sqlalchemy import (
    Boolean,
    Column,
    Index,
    Integer,
    MetaData,
    String,
    Table,
    UniqueConstraint,
)

__all__ = ["assignment_lock", "metadata", "researcher_sessions", "schema_version", "sessions"]

metadata = MetaData()

schema_version = Table(
    "schema_version", metadata,
    Column("version", Integer, primary_key=True),
    Column("applied_at", String(32), nullable=False),
)

assignment_lock = Table(
    "assignment_lock", metadata,
    Column("name", String(32), primary_key=True),
)

sessions = Table(
    "sessions", metadata,
    Column("id", String(32), primary_key=True),
    Column("participant", String(64), nullable=False,
           doc="the exports' pseudonym: the keyed hash of PROLIFIC_PID for its first attempt, "
               "of PROLIFIC_PID and the attempt's number for a later one, or of the session "
               "id when there is no PROLIFIC_PID"),
    Column("prolific_key", String(64), nullable=True,
           doc="keyed hash of PROLIFIC_PID, the same for every attempt of one Prolific ID"),
    Column("study_id", String(64), nullable=True),
    Column("prolific_session_id", String(64), nullable=True),
    Column("preview", Boolean, nullable=False),
    Column("state", String(16), nullable=False),
    Column("created_at", String(32), nullable=False),
    Column("updated_at", String(32), nullable=False, index=True),
    Column("consent_version", String(64), nullable=True),
    Column("design_sha256", String(64), nullable=False),
    Column("address_key", String(64), nullable=True,
           doc="keyed hash of the address the session was started from (the per-address "
               "limit on new sessions); never exported"),
    Index("ix_sessions_address_created", "address_key", "created_at"),
    UniqueConstraint("participant", name="uq_sessions_participant"),
    # One session per Prolific attempt (its STUDY_ID and SESSION_ID), several per
    # PROLIFIC_PID; the index also finds a PROLIFIC_PID's attempts.
    UniqueConstraint("prolific_key", "study_id", "prolific_session_id",
                     name="uq_sessions_prolific_attempt"),
)

researcher_sessions = Table(
    "researcher_sessions", metadata,
    Column("id_sha256", String(64), primary_key=True,
           doc="sha256 of the session id the researcher's cookie carries (the id itself is "
               "never stored)"),
    Column("token_fingerprint", String(64), nullable=False,
           doc="keyed hash of the researcher token the session was opened with: a session "
               "of another token is refused"),
    Column("created_at", String(32), nullable=False),
    Column("expires_at", String(32), nullable=False, index=True),
)
