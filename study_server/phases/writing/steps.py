"""The writing phase's steps: entering it (an empty draft), its part of the participant's
state, reading the story, saving the draft and submitting the story.

The draft is saved with a revision number: a save names the revision it was made from and
is refused (409) when another window of the same session saved in between, so two devices
never overwrite each other unseen. A submission is stored, and the journey moved on, in the
same transaction, before it is acknowledged; a second, different submission is refused and
the first stands (the same one sent again is acknowledged without storing it twice). What a
line may be is :mod:`.validation`'s.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import Connection, Row

from study_server.journey_states import PhaseJourney
from study_server.phases.writing.storage import stories, story
from study_server.phases.writing.validation import WritingDesign, check_draft, check_story
from study_server.services.refusal import Refused
from study_server.storage.db import now_iso

__all__ = ["enter", "read_story", "save_draft", "status", "submit_story"]


def _settings(journey: PhaseJourney) -> WritingDesign:
    return journey.design.phase_settings["writing"]


def enter(journey: PhaseJourney, connection: Connection, session: Row) -> None:
    """Entering the phase: an empty draft."""
    if story(connection, session.id) is None:
        connection.execute(stories.insert().values(
            session_id=session.id, draft=[], revision=0, started_at=now_iso(),
            design_sha256=journey.design.sha256, consent_version=session.consent_version))


def status(journey: PhaseJourney, connection: Connection, session: Row) -> dict[str, Any]:
    """The phase's part of the participant's state."""
    row = story(connection, session.id)
    return {"story": None if row is None else {
        "submitted": row.submitted_at is not None,
        "sentences": len(row.sentences or [])}}


def read_story(journey: PhaseJourney, connection: Connection, session: Row) -> dict[str, Any]:
    """The participant's story: the draft, its revision, the limits, the submission."""
    row = story(connection, session.id)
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


def save_draft(journey: PhaseJourney, connection: Connection, session: Row, lines: Any,
               revision: Any) -> dict[str, Any]:
    """Store the draft made from ``revision``; the new revision."""
    revision = _revision(revision)
    try:
        lines = check_draft(lines, _settings(journey))
    except ValueError as error:
        raise Refused(400, str(error)) from None
    journey.require_phase(session, "writing")
    row = story(connection, session.id)
    if row.revision != revision:
        raise Refused(409, f"the draft changed in another window (revision {row.revision}, "
                           f"not {revision}); reload to see the latest")
    connection.execute(stories.update().where(stories.c.session_id == session.id).values(
        draft=lines, revision=revision + 1, saved_at=now_iso()))
    journey.touch(connection, session.id)
    return {"saved": True, "revision": revision + 1}


def submit_story(journey: PhaseJourney, connection: Connection, session: Row,
                 lines: Any) -> dict[str, Any]:
    """Store the story and end the phase, or refuse it saying why."""
    try:
        sentences = check_story(lines, _settings(journey))
    except ValueError as error:
        raise Refused(400, str(error)) from None
    row = story(connection, session.id)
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
