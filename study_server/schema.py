"""The study's database schema, in SQLAlchemy Core metadata (no dialect's SQL), versioned.

Tables: ``schema_version`` (one row per applied version), ``assignment_lock`` (the row a
balanced assignment locks on PostgreSQL), ``sessions`` (one participant's journey),
``comparisons`` (one pair shown to one participant), ``answers`` (at most one per
comparison), ``stories`` (the writing phase: one story per session, its draft and its
submitted sentences), ``plays`` (a participant playing Pharmacy World,
:mod:`study_server.play`) and ``play_steps`` (each acknowledged step of a play, once). The
view ``answers_export`` has exactly the columns of
``analysis.answers_schema`` and is what the analysis reads: ``SELECT * FROM answers_export``.

Times are ISO 8601 UTC text (``2024-05-01T12:00:00.000000Z``): it sorts as time does and
reads back the same on every database.
"""

from __future__ import annotations

from sqlalchemy import (
    JSON,
    Boolean,
    Column,
    Float,
    ForeignKey,
    Index,
    Integer,
    MetaData,
    Select,
    String,
    Table,
    Text,
    UniqueConstraint,
    select,
)

from analysis.answers_schema import column_names
from study_server.phases import phase_states

__all__ = [
    "ACTIVE_STATES",
    "SCHEMA_VERSION",
    "STATES",
    "answers",
    "answers_export_query",
    "assignment_lock",
    "comparisons",
    "metadata",
    "play_steps",
    "plays",
    "published_agents",
    "schema_version",
    "sessions",
    "stories",
    "workbench_jobs",
    "workbench_projects",
    "workbench_tables",
    "workbench_versions",
]

SCHEMA_VERSION = 5
"""Bump with a migration in ``db.py`` whenever a table changes."""
STATES = ("consent", "instructions", *phase_states(), "completed", "ended_early", "declined",
          "abandoned")
"""A participant's journey: consent -> instructions -> each phase of the design (its
state, e.g. comparing) -> completed (or left, or abandoned: idle past the design's
``abandon_after_minutes`` when a slot was needed); see :mod:`study_server.phases`."""
ACTIVE_STATES = ("consent", "instructions", *phase_states())
"""States of a session that may still change."""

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
           doc="keyed hash of PROLIFIC_PID, or of the session id when there is none"),
    Column("prolific_key", String(64), unique=True, nullable=True,
           doc="keyed hash of PROLIFIC_PID, to return a participant to their session"),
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
)

comparisons = Table(
    "comparisons", metadata,
    Column("token", String(32), primary_key=True),
    Column("session_id", String(32), ForeignKey("sessions.id"), nullable=False),
    Column("position", Integer, nullable=False, doc="1-based place in the sequence"),
    Column("condition", String(2), nullable=False, index=True),
    Column("other_agent", String(16), nullable=False),
    Column("quixote_position", Integer, nullable=False),
    Column("first_sha256", String(64), nullable=False),
    Column("second_sha256", String(64), nullable=False),
    Column("shown_at", String(32), nullable=True),
    Column("first_ended_at", String(32), nullable=True),
    Column("second_ended_at", String(32), nullable=True),
    Column("first_watch_seconds", Float, nullable=True),
    Column("second_watch_seconds", Float, nullable=True),
    Column("first_server_seconds", Float, nullable=True,
           doc="server clock: from when replay 1 could start to its reported end"),
    Column("second_server_seconds", Float, nullable=True,
           doc="server clock: from when replay 2 could start to its reported end"),
    UniqueConstraint("session_id", "position"),
)

answers = Table(
    "answers", metadata,
    Column("id", String(32), primary_key=True),
    Column("comparison_token", String(32), ForeignKey("comparisons.token"), nullable=False,
           unique=True),
    Column("answer", String(8), nullable=False),
    Column("choice", String(8), nullable=False),
    Column("answered_at", String(32), nullable=False),
    Column("design_sha256", String(64), nullable=False),
    Column("consent_version", String(64), nullable=False),
    Column("assignment", String(16), nullable=False),
    Column("stimulus_layout", String(16), nullable=False),
    Column("playback_speed", Float, nullable=False),
    Column("captions", Boolean, nullable=False),
    Column("rewatch", Boolean, nullable=False),
    Column("step_counter", Boolean, nullable=True),
)

plays = Table(
    "plays", metadata,
    Column("id", String(32), primary_key=True, doc="opaque token naming the play"),
    Column("session_id", String(32), ForeignKey("sessions.id"), nullable=False, unique=True),
    Column("condition", String(2), nullable=False, index=True,
           doc="C1-C3, assigned by the server; forces the examinations' outcomes"),
    Column("preview", Boolean, nullable=False),
    Column("state", String(16), nullable=False,
           doc="playing, then home, step_limit or gave_up"),
    Column("steps", Integer, nullable=False, doc="acknowledged steps so far"),
    Column("step_limit", Integer, nullable=False),
    Column("world_state", String(64), nullable=False,
           doc="the world state after the last step (agents.rules.WorldState, comma-joined)"),
    Column("started_at", String(32), nullable=False),
    Column("updated_at", String(32), nullable=False),
    Column("ended_at", String(32), nullable=True),
    Column("design_sha256", String(64), nullable=False),
)

play_steps = Table(
    "play_steps", metadata,
    Column("play_id", String(32), ForeignKey("plays.id"), primary_key=True),
    Column("step", Integer, primary_key=True, doc="1-based, the client's step number"),
    Column("action", String(40), nullable=False, doc="the full label, e.g. 'Go inside Bank'"),
    Column("examination", String(8), nullable=True, doc="success or failure"),
    Column("changed", Boolean, nullable=False),
    Column("world_state", String(64), nullable=False, doc="the world state after the step"),
    Column("stored_at", String(32), nullable=False),
)


stories = Table(
    "stories", metadata,
    Column("number", Integer, primary_key=True, autoincrement=True,
           doc="the story's id in exports; its sentences are number * 100 + line"),
    Column("session_id", String(32), ForeignKey("sessions.id"), nullable=False, unique=True),
    Column("draft", JSON, nullable=False, doc="the lines as last saved, a list of strings"),
    Column("revision", Integer, nullable=False, doc="how many times the draft was saved"),
    Column("started_at", String(32), nullable=False),
    Column("saved_at", String(32), nullable=True),
    Column("sentences", JSON, nullable=True, doc="the submitted story, a list of strings"),
    Column("submitted_at", String(32), nullable=True),
    Column("design_sha256", String(64), nullable=False),
    Column("consent_version", String(64), nullable=True),
)


# -- the workbench (study_server.workbench): stories -> events -> mapping -> agent ----------
workbench_projects = Table(
    "workbench_projects", metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("name", String(64), nullable=False, unique=True),
    Column("created_at", String(32), nullable=False),
    Column("head", Integer, nullable=False, doc="number of the latest version"),
)

workbench_versions = Table(
    "workbench_versions", metadata,
    Column("project_id", Integer, ForeignKey("workbench_projects.id"), primary_key=True),
    Column("number", Integer, primary_key=True, doc="1, 2, ... in the order saved"),
    Column("created_at", String(32), nullable=False),
    Column("base", Integer, nullable=True, doc="the version the edit was made on"),
    Column("edit", Text, nullable=False, doc="the edit, as JSON"),
    Column("touches", Text, nullable=False, doc="JSON list of what the edit changed"),
    Column("summary", String(300), nullable=False),
    Column("state", Text, nullable=False, doc="the whole project after the edit, as JSON"),
)

workbench_jobs = Table(
    "workbench_jobs", metadata,
    Column("id", String(32), primary_key=True),
    Column("project_id", Integer, ForeignKey("workbench_projects.id"), nullable=False),
    Column("version", Integer, nullable=False),
    Column("status", String(16), nullable=False, doc="queued, running, done or failed"),
    Column("progress", Float, nullable=False, doc="0 to 1"),
    Column("message", Text, nullable=False),
    Column("settings", Text, nullable=False, doc="JSON: episodes, seed"),
    Column("result", Text, nullable=True, doc="JSON: the trained agent's verdicts and files"),
    Column("created_at", String(32), nullable=False),
    Column("updated_at", String(32), nullable=False),
)

published_agents = Table(
    "published_agents", metadata,
    Column("name", String(16), primary_key=True, doc="the agent's name in study designs"),
    Column("project_id", Integer, ForeignKey("workbench_projects.id"), nullable=False),
    Column("version", Integer, nullable=False),
    Column("job_id", String(32), ForeignKey("workbench_jobs.id"), nullable=False),
    Column("folder", Text, nullable=False, doc="the folder of its replays"),
    Column("replays", Text, nullable=False,
           doc="JSON list of {condition, file, sha256}, one replay per condition"),
    Column("created_at", String(32), nullable=False),
)

workbench_tables = (workbench_projects, workbench_versions, workbench_jobs, published_agents)
"""The tables schema version 5 adds."""

def answers_export_query() -> Select:
    """Every answer in the columns of ``analysis.answers_schema``, in that order."""
    s, c, a = sessions.c, comparisons.c, answers.c
    columns = {
        "answer_id": a.id,
        "participant": s.participant,
        "session_id": s.id,
        "preview": s.preview,
        "condition": c.condition,
        "comparison": c.other_agent,
        "quixote_position": c.quixote_position,
        "answer": a.answer,
        "choice": a.choice,
        "comparison_index": c.position,
        "answered_at": a.answered_at,
        "first_replay_sha256": c.first_sha256,
        "second_replay_sha256": c.second_sha256,
        "first_watch_seconds": c.first_watch_seconds,
        "second_watch_seconds": c.second_watch_seconds,
        "first_server_seconds": c.first_server_seconds,
        "second_server_seconds": c.second_server_seconds,
        "design_sha256": a.design_sha256,
        "consent_version": a.consent_version,
        "assignment": a.assignment,
        "stimulus_layout": a.stimulus_layout,
        "playback_speed": a.playback_speed,
        "captions": a.captions,
        "rewatch": a.rewatch,
        "step_counter": a.step_counter,
    }
    if tuple(columns) != column_names():
        raise ValueError(f"export columns {tuple(columns)!r} differ from the answers schema's "
                         f"{column_names()!r}")
    joined = answers.join(comparisons, a.comparison_token == c.token).join(
        sessions, c.session_id == s.id)
    return (select(*(col.label(name) for name, col in columns.items()))
            .select_from(joined).order_by(a.answered_at, a.id))
