"""The writing phase's storage: its table ``stories`` (one story per session, its draft and
its submission) and the researcher's exports (the steps that write it: :mod:`.steps`).

The draft is saved with a revision number: a save names the revision it was made from and
is refused (409) when another window of the same session saved in between, so two devices
never overwrite each other unseen. A submission is stored, and the journey moved on, in the
same transaction, before it is acknowledged; a second, different submission is refused and
the first stands (the same one sent again is acknowledged without storing it twice).

Exports hold the submitted stories of non-preview sessions (``preview=True`` adds the
preview ones) in submission order. In the numbered format each sentence is a line
``<id> <sentence>`` and each story ends with a line ``###``; a sentence's id is its story's
number x 100 + its line (story 12's third sentence is ``1203``), so ids are unique and never
change when more stories arrive. A sentence that would not read back as written (the
separator ``###``, which only a story stored before the writing phase refused it can hold)
makes the numbered export a ``ValueError`` naming its story and line, rather than a file
the reader misreads; the JSONL export holds every story as stored. In JSONL each story is
``{"id", "sentences", "participant", "submitted_at"}``; ``participant`` is the keyed hash of
PROLIFIC_PID, as in the answer export, and ``prolific_attempts`` (only for a session with a
PROLIFIC_PID) how many sessions that Prolific ID started, more than 1 for a story from a
repeated Prolific ID (:mod:`study_server.storage.attempts`). The numbered format holds the
sentences alone (a reader of it takes every line as a sentence): the JSONL says which
stories are whose.
"""

from __future__ import annotations

import json
from typing import Any

from sqlalchemy import JSON, Column, Connection, ForeignKey, Integer, Row, String, Table, select

from agents.story_learning.numbered_format import STORY_SEPARATOR, numbered_line
from study_server.journey_states import ACTIVE_STATES
from study_server.storage.attempts import prolific_attempt_counts
from study_server.storage.db import now_iso
from study_server.storage.tables import metadata, sessions

__all__ = ["stories", "stories_jsonl", "stories_numbered", "story", "story_rows"]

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


def story(connection: Connection, session_id: str) -> Row | None:
    """The session's story row, or None."""
    return connection.execute(
        select(stories).where(stories.c.session_id == session_id)).first()


def story_rows(connection: Connection, abandon_after_minutes: float) -> list[dict[str, Any]]:
    """Every story with its state: submitted, writing, ended_early or abandoned."""
    counts = prolific_attempt_counts()
    query = (select(stories, sessions.c.participant, sessions.c.preview,
                    sessions.c.state.label("session_state"), sessions.c.updated_at,
                    counts.c.attempts)
             .join(sessions, stories.c.session_id == sessions.c.id)
             .outerjoin(counts, counts.c.prolific_key == sessions.c.prolific_key)
             .order_by(stories.c.number))
    cutoff = now_iso(-60.0 * abandon_after_minutes)
    rows = []
    for row in connection.execute(query):
        if row.submitted_at is not None:
            state = "submitted"
        elif row.session_state in ACTIVE_STATES:
            state = "abandoned" if row.updated_at < cutoff else "writing"
        else:
            state = row.session_state
        rows.append({
            "id": str(row.number), "participant": row.participant,
            "preview": bool(row.preview), "state": state,
            "sentences": row.sentences if row.submitted_at else row.draft,
            "revision": row.revision, "started_at": row.started_at,
            "saved_at": row.saved_at, "submitted_at": row.submitted_at,
            "prolific_attempts": None if row.attempts is None else int(row.attempts),
        })
    return rows


def _submitted(rows: list[dict[str, Any]], preview: bool) -> list[dict[str, Any]]:
    chosen = [r for r in rows if r["state"] == "submitted" and (preview or not r["preview"])]
    return sorted(chosen, key=lambda r: (r["submitted_at"], int(r["id"])))


def stories_numbered(rows: list[dict[str, Any]], preview: bool = False) -> str:
    """The submitted stories in the numbered format (``<id> <sentence>``, ``###``);
    ``ValueError`` naming the story and line of a sentence that would not read back."""
    lines = []
    for row in _submitted(rows, preview):
        number = int(row["id"])
        for index, sentence in enumerate(row["sentences"], start=1):
            try:
                lines.append(numbered_line(number * 100 + index, sentence))
            except ValueError as error:
                raise ValueError(f"story {number}, line {index}: {error}; the numbered export "
                                 "cannot hold it (stories.jsonl holds it as stored)") from None
        lines.append(STORY_SEPARATOR)
    return "".join(line + "\n" for line in lines)


def stories_jsonl(rows: list[dict[str, Any]], preview: bool = False) -> str:
    """The submitted stories as JSON lines ``{"id", "sentences", "participant", ...}``."""
    return "".join(json.dumps({
        "id": row["id"], "sentences": row["sentences"], "participant": row["participant"],
        "submitted_at": row["submitted_at"], **({"preview": True} if row["preview"] else {}),
        **({"prolific_attempts": row["prolific_attempts"]}
           if row["prolific_attempts"] is not None else {}),
    }, ensure_ascii=False) + "\n" for row in _submitted(rows, preview))
