"""What the researcher reads: the answers in the analysis's columns, Table 1, and the
participants with their states.

The answers come from the same query as the database view ``answers_export``, so a CSV or
JSON export and ``SELECT * FROM answers_export`` agree column for column. The participant
column is already a keyed hash of PROLIFIC_PID; the raw id is never stored.
"""

from __future__ import annotations

import csv
import io
import json
from typing import Any

from sqlalchemy import Connection, func, select

from analysis.answers_schema import ANSWER_COLUMNS, column_names
from study_server.db import now_iso
from study_server.design import StudyDesign
from study_server.schema import ACTIVE_STATES, answers, answers_export_query, comparisons, sessions

__all__ = ["answer_rows", "answers_csv", "answers_json", "participant_rows", "table1"]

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


def table1(connection: Connection, design: StudyDesign) -> dict[str, Any]:
    """The paper's Table 1, live: answers per comparison agent x condition (no previews)."""
    query = (select(comparisons.c.other_agent, comparisons.c.condition, func.count())
             .select_from(answers.join(comparisons,
                                       answers.c.comparison_token == comparisons.c.token)
                          .join(sessions, comparisons.c.session_id == sessions.c.id))
             .where(sessions.c.preview.is_(False))
             .group_by(comparisons.c.other_agent, comparisons.c.condition))
    counts = {agent: dict.fromkeys(design.conditions, 0) for agent in design.comparison_agents}
    for agent, condition, n in connection.execute(query):
        counts.setdefault(agent, {})[condition] = n
    return {"conditions": list(design.conditions), "counts": counts}


def participant_rows(connection: Connection, design: StudyDesign) -> list[dict[str, Any]]:
    """Every session: pseudonym, state (``abandoned`` when idle too long), answers given."""
    answered = (select(comparisons.c.session_id, func.count().label("n"))
                .select_from(answers.join(comparisons,
                                          answers.c.comparison_token == comparisons.c.token))
                .group_by(comparisons.c.session_id).subquery())
    query = (select(sessions, func.coalesce(answered.c.n, 0).label("answered"))
             .outerjoin(answered, answered.c.session_id == sessions.c.id)
             .order_by(sessions.c.created_at))
    cutoff = now_iso(-60.0 * design.abandon_after_minutes)
    return [{
        "participant": row.participant,
        "session_id": row.id,
        "preview": bool(row.preview),
        "state": row.state,
        "abandoned": row.state in ACTIVE_STATES and row.updated_at < cutoff,
        "answered": int(row.answered),
        "created_at": row.created_at,
        "updated_at": row.updated_at,
    } for row in connection.execute(query)]
