"""The comparisons phase's storage: its tables, and what the researcher reads of them (the
answers in the analysis's columns, the participants with their states; Table 1 is counted
from the answers by the analysis package: :mod:`.answer_tables`).

Tables: ``comparisons`` (one pair shown to one participant) and ``answers`` (at most one per
comparison). The view ``answers_export`` (:data:`VIEWS`) has exactly the columns of
``analysis.answers_schema``; the answers exports come from the same query, so a CSV or JSON
export and ``SELECT * FROM answers_export`` agree column for column. The participant column
is already a keyed hash of PROLIFIC_PID (with the attempt's number, for a later attempt of
one Prolific ID: :mod:`study_server.services.joining`); the raw id is never stored. Both the
answers and the participants list count each PROLIFIC_PID's attempts
(``prolific_attempts``), so that every attempt of one Prolific ID is seen, flagged.
"""

from __future__ import annotations

import csv
import io
import json
from typing import Any

from sqlalchemy import (
    Boolean,
    Column,
    Connection,
    Float,
    ForeignKey,
    Integer,
    Select,
    String,
    Table,
    UniqueConstraint,
    func,
    select,
)

from analysis.answers_schema import ANSWER_COLUMNS, column_names
from study_server.journey_states import ACTIVE_STATES
from study_server.storage.attempts import prolific_attempt_counts
from study_server.storage.db import now_iso
from study_server.storage.tables import metadata, sessions

__all__ = ["VIEWS", "answer_rows", "answers", "answers_csv", "answers_export_query",
           "answers_json", "comparisons", "participant_rows"]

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


def answers_export_query() -> Select:
    """Every answer in the columns of ``analysis.answers_schema``, in that order."""
    s, c, a = sessions.c, comparisons.c, answers.c
    counts = prolific_attempt_counts()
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
        "prolific_attempts": counts.c.attempts,
    }
    if tuple(columns) != column_names():
        raise ValueError(f"export columns {tuple(columns)!r} differ from the answers schema's "
                         f"{column_names()!r}")
    joined = answers.join(comparisons, a.comparison_token == c.token).join(
        sessions, c.session_id == s.id).outerjoin(counts, counts.c.prolific_key == s.prolific_key)
    return (select(*(col.label(name) for name, col in columns.items()))
            .select_from(joined).order_by(a.answered_at, a.id))


VIEWS = {"answers_export": answers_export_query}
"""The views this phase defines: ``{name: its query}``."""

_CONVERT = {"bool": lambda v: None if v is None else bool(v),
            "int": lambda v: None if v is None else int(v),
            "float": lambda v: None if v is None else float(v),
            "str": lambda v: v, "datetime": lambda v: v}


def answer_rows(connection: Connection) -> list[dict[str, Any]]:
    """Every answer (preview ones marked), one dict per answer in the schema's columns."""
    rows = connection.execute(answers_export_query()).mappings()
    return [{column.name: _CONVERT[column.dtype](row[column.name])
             for column in ANSWER_COLUMNS} for row in rows]


def answers_csv(rows: list[dict[str, Any]]) -> str:
    """The answers as CSV: a header of the schema's columns, ``true``/``false`` booleans."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=column_names(), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("true" if v else "false") if isinstance(v, bool) else v
                         for k, v in row.items()})
    return buffer.getvalue()


def answers_json(rows: list[dict[str, Any]]) -> str:
    """The answers as a JSON array of objects keyed by the schema's columns."""
    return json.dumps(rows, indent=1)


def participant_rows(connection: Connection,
                     abandon_after_minutes: float) -> list[dict[str, Any]]:
    """Every session, oldest first: pseudonym, state (``abandoned`` when idle past
    ``abandon_after_minutes``), answers given, and its Prolific attempt: the link's
    ``STUDY_ID`` and ``SESSION_ID``, the keyed hash of its ``PROLIFIC_PID`` (the same for
    every attempt of one Prolific ID), which attempt it is, how many that ID started, and
    ``repeated_prolific_id`` when more than one."""
    answered = (select(comparisons.c.session_id, func.count().label("n"))
                .select_from(answers.join(comparisons,
                                          answers.c.comparison_token == comparisons.c.token))
                .group_by(comparisons.c.session_id).subquery())
    counts = prolific_attempt_counts()
    query = (select(sessions, func.coalesce(answered.c.n, 0).label("answered"),
                    counts.c.attempts)
             .outerjoin(answered, answered.c.session_id == sessions.c.id)
             .outerjoin(counts, counts.c.prolific_key == sessions.c.prolific_key)
             .order_by(sessions.c.created_at, sessions.c.id))
    cutoff = now_iso(-60.0 * abandon_after_minutes)
    seen: dict[str, int] = {}
    people = []
    for row in connection.execute(query):
        if row.prolific_key is not None:
            seen[row.prolific_key] = seen.get(row.prolific_key, 0) + 1
        people.append({
            "participant": row.participant,
            "session_id": row.id,
            "preview": bool(row.preview),
            "state": row.state,
            "abandoned": row.state in ACTIVE_STATES and row.updated_at < cutoff,
            "answered": int(row.answered),
            "created_at": row.created_at,
            "updated_at": row.updated_at,
            "prolific_pseudonym": row.prolific_key,
            "study_id": row.study_id,
            "prolific_session_id": row.prolific_session_id,
            "attempt": seen.get(row.prolific_key),
            "prolific_attempts": None if row.attempts is None else int(row.attempts),
            "repeated_prolific_id": row.attempts is not None and row.attempts > 1,
        })
    return people
