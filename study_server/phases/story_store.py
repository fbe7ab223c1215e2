"""The writing phase's storage: one story per session, its draft and its submission, and the
researcher's exports.

The draft is saved with a revision number: a save names the revision it was made from and
is refused (409) when another window of the same session saved in between, so two devices
never overwrite each other unseen. A submission is stored, and the journey moved on, in the
same transaction, before it is acknowledged; a second, different submission is refused and
the first stands (the same one sent again is acknowledged without storing it twice).

Exports hold the submitted stories of non-preview sessions (``preview=True`` adds the
preview ones) in submission order. In the numbered format each sentence is a line
``<id> <sentence>`` and each story ends with a line ``###``; a sentence's id is its story's
number x 100 + its line (story 12's third sentence is ``1203``), so ids are unique and never
change when more stories arrive. In JSONL each story is ``{"id", "sentences",
"participant", "submitted_at"}``; ``participant`` is the keyed hash of PROLIFIC_PID, as in
the answer export.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

from sqlalchemy import Connection, Row, select

from study_server.db import now_iso
from study_server.journey import Refused
from study_server.phases.story_rules import WritingDesign, check_draft, check_story
from study_server.schema import ACTIVE_STATES, sessions, stories

if TYPE_CHECKING:
    from study_server.journey import Journey

__all__ = [
    "begin_story",
    "read_story",
    "save_draft",
    "stories_jsonl",
    "stories_numbered",
    "story_rows",
    "story_status",
    "submit_story",
]


def _settings(journey: Journey) -> WritingDesign:
    return journey.design.phase_settings["writing"]


def _story(connection: Connection, session_id: str) -> Row | None:
    return connection.execute(
        select(stories).where(stories.c.session_id == session_id)).first()


def begin_story(journey: Journey, connection: Connection, session: Row) -> None:
    """Entering the phase: an empty draft."""
    if _story(connection, session.id) is None:
        connection.execute(stories.insert().values(
            session_id=session.id, draft=[], revision=0, started_at=now_iso(),
            design_sha256=journey.design.sha256, consent_version=session.consent_version))


def story_status(journey: Journey, connection: Connection, session: Row) -> dict[str, Any]:
    """The phase's part of the participant's state."""
    row = _story(connection, session.id)
    return {"story": None if row is None else {
        "submitted": row.submitted_at is not None,
        "sentences": len(row.sentences or [])}}


def read_story(journey: Journey, connection: Connection, session: Row) -> dict[str, Any]:
    """The participant's story: the draft, its revision, the limits, the submission."""
    row = _story(connection, session.id)
    if row is None:
        raise Refused(409, f"no story to write in state {session.state!r}")
    return {"lines": row.draft, "revision": row.revision,
            "submitted": row.submitted_at is not None, "sentences": row.sentences,
            "limits": _settings(journey).limits()}


def _revision(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise Refused(400, f"revision {value!r} is not valid; expected the revision the "
                           "draft was made from (a whole number from 0)")
    return value


def save_draft(journey: Journey, connection: Connection, session: Row, lines: Any,
               revision: Any) -> dict[str, Any]:
    """Store the draft made from ``revision``; the new revision."""
    revision = _revision(revision)
    try:
        lines = check_draft(lines, _settings(journey))
    except ValueError as error:
        raise Refused(400, str(error)) from None
    journey.require_phase(session, "writing")
    row = _story(connection, session.id)
    if row.revision != revision:
        raise Refused(409, f"the draft changed in another window (revision {row.revision}, "
                           f"not {revision}); reload to see the latest")
    connection.execute(stories.update().where(stories.c.session_id == session.id).values(
        draft=lines, revision=revision + 1, saved_at=now_iso()))
    journey.touch(connection, session.id)
    return {"saved": True, "revision": revision + 1}


def submit_story(journey: Journey, connection: Connection, session: Row,
                 lines: Any) -> dict[str, Any]:
    """Store the story and end the phase, or refuse it saying why."""
    try:
        sentences = check_story(lines, _settings(journey))
    except ValueError as error:
        raise Refused(400, str(error)) from None
    row = _story(connection, session.id)
    if row is not None and row.submitted_at is not None:
        if row.sentences != sentences:
            raise Refused(409, "this story was already submitted; the first submission "
                               "stands and a different one is refused")
        return {"stored": True, "repeated": True}
    journey.require_phase(session, "writing")
    connection.execute(stories.update().where(stories.c.session_id == session.id).values(
        draft=sentences, sentences=sentences, submitted_at=now_iso(),
        revision=row.revision + 1, saved_at=now_iso()))
    journey.advance(connection, session)
    return {"stored": True, "repeated": False}


def story_rows(connection: Connection, abandon_after_minutes: float) -> list[dict[str, Any]]:
    """Every story with its state: submitted, writing, ended_early or abandoned."""
    query = (select(stories, sessions.c.participant, sessions.c.preview,
                    sessions.c.state.label("session_state"), sessions.c.updated_at)
             .join(sessions, stories.c.session_id == sessions.c.id)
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
        })
    return rows


def _submitted(rows: list[dict[str, Any]], preview: bool) -> list[dict[str, Any]]:
    chosen = [r for r in rows if r["state"] == "submitted" and (preview or not r["preview"])]
    return sorted(chosen, key=lambda r: (r["submitted_at"], int(r["id"])))


def stories_numbered(rows: list[dict[str, Any]], preview: bool = False) -> str:
    """The submitted stories in the numbered format (``<id> <sentence>``, ``###``)."""
    lines = []
    for row in _submitted(rows, preview):
        number = int(row["id"])
        lines += [f"{number * 100 + index} {sentence}"
                  for index, sentence in enumerate(row["sentences"], start=1)]
        lines.append("###")
    return "".join(line + "\n" for line in lines)


def stories_jsonl(rows: list[dict[str, Any]], preview: bool = False) -> str:
    """The submitted stories as JSON lines ``{"id", "sentences", "participant", ...}``."""
    return "".join(json.dumps({
        "id": row["id"], "sentences": row["sentences"], "participant": row["participant"],
        "submitted_at": row["submitted_at"], **({"preview": True} if row["preview"] else {}),
    }, ensure_ascii=False) + "\n" for row in _submitted(rows, preview))
