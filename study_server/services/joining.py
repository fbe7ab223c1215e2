"""Joining the study: who gets a session row, when, and who may return to one.

Opening the study link writes nothing: the browser's signed cookie carries the link's
parameters (``PROLIFIC_PID`` already pseudonymised) as a *visitor*, whose state is
``consent`` (:func:`pending_state`). The session row is written when the visitor answers the
consent question (:func:`join`), subject to the per-address limit
(:mod:`study_server.services.limits`). A browser without the session's cookie returns to a
``PROLIFIC_PID``'s session only when the link's ``STUDY_ID`` and ``SESSION_ID`` match the
stored ones too (:func:`returning`; Prolific gives each attempt its own ``SESSION_ID``), so
knowing someone's participant id is not enough to take over their session.
"""

from __future__ import annotations

import hmac
import secrets
from typing import Any, Protocol

from sqlalchemy import Connection, Engine, Row, select
from sqlalchemy.exc import IntegrityError

from study_server.design import StudyDesign
from study_server.services.limits import SessionLimit
from study_server.services.refusal import Refused
from study_server.storage.db import now_iso, read_transaction
from study_server.storage.group_commit import GroupCommit
from study_server.storage.tables import sessions


class Journey(Protocol):
    """What joining uses of the study's journey (:class:`study_server.services.journey.
    Journey`, which uses this module to let participants in)."""

    design: StudyDesign
    engine: Engine
    session_limit: SessionLimit
    writes: GroupCommit

    def pseudonym(self, kind: str, value: str) -> str:
        """A keyed hash of ``value``."""

__all__ = ["insert_session", "join", "pending_state", "resume", "returning"]


def resume(found: Row, study_id: str | None, prolific_session_id: str | None) -> str:
    """``found``'s session id when the link's STUDY_ID and SESSION_ID match its own (both
    stored, both given); else refused (409)."""
    def same(stored: str | None, given: str | None) -> bool:
        return (stored is not None and given is not None
                and hmac.compare_digest(stored.encode(), given.encode()))

    if same(found.study_id, study_id) and same(found.prolific_session_id,
                                               prolific_session_id):
        return found.id
    raise Refused(409, "this PROLIFIC_PID already has a session, started in another "
                       "browser; continue in that browser, or open the study again from "
                       "the link Prolific gives for the same attempt (with its STUDY_ID "
                       "and SESSION_ID)")


def returning(journey: Journey, prolific_key: str | None, study_id: str | None,
              prolific_session_id: str | None) -> str | None:
    """The session a new browser may return to (see :func:`resume`); None when this
    pseudonymised PROLIFIC_PID (or None) has no session yet."""
    if prolific_key is None:
        return None
    with read_transaction(journey.engine) as connection:
        found = connection.execute(
            select(sessions).where(sessions.c.prolific_key == prolific_key)).first()
    return None if found is None else resume(found, study_id, prolific_session_id)


def pending_state(design: StudyDesign) -> dict[str, Any]:
    """:meth:`Journey.state` of a visitor who has not answered the consent question yet."""
    state: dict[str, Any] = {"state": "consent", "preview": False, "phase": None,
                             "phases": list(design.phases)}
    if "comparisons" in design.phases:
        state.update(comparison=None, index=None, total=len(design.conditions), answered=0)
    return {**state, "code": None, "redirect": None}


def insert_session(journey: Journey, connection: Connection, key: str | None,
                   study_id: str | None, prolific_session_id: str | None,
                   **values: Any) -> str:
    """Write a new session row (``values``: its state and the like); its id."""
    session_id = secrets.token_urlsafe(16)
    now = now_iso()
    connection.execute(sessions.insert().values(
        id=session_id, participant=key or journey.pseudonym("session", session_id),
        prolific_key=key, study_id=study_id, prolific_session_id=prolific_session_id,
        created_at=now, updated_at=now, design_sha256=journey.design.sha256, **values))
    return session_id


def join(journey: Journey, visitor: dict[str, Any], agree: bool, address: str | None) -> str:
    """Answer the consent question for a visitor: the session row is written now, in state
    ``instructions`` (agreed) or ``declined``; its id.

    ``visitor`` holds the link's ``pid`` (pseudonymised), ``study`` and ``session``. A
    PROLIFIC_PID that has a session meanwhile returns to it when :func:`resume` allows; a
    new session from an address over the per-address limit is refused (429).
    """
    key, study_id, prolific_session_id = (visitor.get("pid"), visitor.get("study"),
                                          visitor.get("session"))
    address_key = journey.pseudonym("address", address) if address else None
    design = journey.design

    def store(connection: Connection) -> str:
        if key is not None:
            found = connection.execute(
                select(sessions).where(sessions.c.prolific_key == key)).first()
            if found is not None:
                return resume(found, study_id, prolific_session_id)
        refusal = journey.session_limit.refusal(connection, address_key)
        if refusal is not None:
            raise Refused(429, refusal)
        return insert_session(
            journey, connection, key, study_id, prolific_session_id, preview=False,
            state="instructions" if agree else "declined", address_key=address_key,
            consent_version=design.consent_version if agree else None)

    try:
        return journey.writes.run(store)
    except IntegrityError:  # the same PROLIFIC_PID joined at once through another server
        return journey.writes.run(store)
