"""Joining the study: who gets a session row, when, and who may return to one.

Opening the study link writes nothing: the browser's signed cookie carries the link's
parameters (``PROLIFIC_PID`` already pseudonymised) as a *visitor*, whose state is
``consent`` (:func:`pending_state`). The session row is written when the visitor answers the
consent question (:func:`join`), subject to the per-address limit
(:mod:`study_server.services.limits`).

A session is one Prolific *attempt*: its ``PROLIFIC_PID`` with the link's ``STUDY_ID`` and
``SESSION_ID`` (Prolific gives each attempt its own ``SESSION_ID``). A browser without the
session's cookie returns to a session only when all three match the stored ones
(:func:`returning`); any other link is an attempt of its own. So knowing someone's
participant id opens neither their session nor a way to block it: consenting first with a
victim's ``PROLIFIC_PID`` and a made-up ``SESSION_ID`` makes one more attempt, and the
victim's real link still opens theirs.

Each attempt is its own participant in the exports, so the analysis never merges two
people's answers: the first attempt of a ``PROLIFIC_PID`` is named by its keyed hash (as
every session was before attempts), each later one by a keyed hash of that and its number
(:func:`open_attempt`). The researcher sees every attempt, flagged: the participants list
and the answers export count the attempts of each ``PROLIFIC_PID``
(:mod:`study_server.phases.comparisons.storage`).
"""

from __future__ import annotations

import hmac
import secrets
from collections.abc import Callable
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

__all__ = ["join", "open_attempt", "pending_state", "returning", "written_once"]

_RACES = 16
"""How many times one join may run when others of its PROLIFIC_PID are written at once."""


def _attempts(connection: Connection, prolific_key: str | None) -> list[Row]:
    """Every session of a pseudonymised PROLIFIC_PID (none for None), oldest first."""
    if prolific_key is None:
        return []
    return connection.execute(
        select(sessions.c.id, sessions.c.study_id, sessions.c.prolific_session_id)
        .where(sessions.c.prolific_key == prolific_key)
        .order_by(sessions.c.created_at)).all()


def _same_attempt(found: list[Row], study_id: str | None,
                  prolific_session_id: str | None) -> str | None:
    """The id of the session among ``found`` whose STUDY_ID and SESSION_ID are the link's
    (both stored, both given; compared in constant time), or None."""
    def same(stored: str | None, given: str | None) -> bool:
        return (stored is not None and given is not None
                and hmac.compare_digest(stored.encode(), given.encode()))

    return next((row.id for row in found if same(row.study_id, study_id)
                 and same(row.prolific_session_id, prolific_session_id)), None)


def returning(journey: Journey, prolific_key: str | None, study_id: str | None,
              prolific_session_id: str | None) -> str | None:
    """The session a new browser returns to: that of exactly this attempt (the same
    PROLIFIC_PID, STUDY_ID and SESSION_ID); None for an attempt not started yet."""
    if prolific_key is None:
        return None
    with read_transaction(journey.engine) as connection:
        return _same_attempt(_attempts(connection, prolific_key), study_id,
                             prolific_session_id)


def pending_state(design: StudyDesign) -> dict[str, Any]:
    """:meth:`Journey.state` of a visitor who has not answered the consent question yet."""
    state: dict[str, Any] = {"state": "consent", "preview": False, "phase": None,
                             "phases": list(design.phases)}
    if "comparisons" in design.phases:
        state.update(comparison=None, index=None, total=len(design.conditions), answered=0)
    return {**state, "code": None, "redirect": None}


def _insert_session(journey: Journey, connection: Connection, key: str | None,
                    study_id: str | None, prolific_session_id: str | None,
                    earlier_attempts: int = 0, **values: Any) -> str:
    """Write a new session row (``values``: its state and the like); its id. Its
    participant is the keyed hash of PROLIFIC_PID (``key``) for a first attempt, of ``key``
    and the attempt's number after ``earlier_attempts``, or of the session id without one."""
    session_id = secrets.token_urlsafe(16)
    if key is None:
        participant = journey.pseudonym("session", session_id)
    elif earlier_attempts == 0:
        participant = key
    else:
        participant = journey.pseudonym("attempt", f"{key}:{earlier_attempts + 1}")
    now = now_iso()
    connection.execute(sessions.insert().values(
        id=session_id, participant=participant,
        prolific_key=key, study_id=study_id, prolific_session_id=prolific_session_id,
        created_at=now, updated_at=now, design_sha256=journey.design.sha256, **values))
    return session_id


def open_attempt(journey: Journey, connection: Connection, key: str | None,
                 study_id: str | None, prolific_session_id: str | None,
                 refusal: Callable[[], str | None] = lambda: None, **values: Any) -> str:
    """The session of this attempt: the stored one (the same PROLIFIC_PID, STUDY_ID and
    SESSION_ID), else a new row (``values``), unless ``refusal()`` says why not (429)."""
    found = _attempts(connection, key)
    stored = _same_attempt(found, study_id, prolific_session_id)
    if stored is not None:
        return stored
    refused = refusal()
    if refused is not None:
        raise Refused(429, refused)
    return _insert_session(journey, connection, key, study_id, prolific_session_id,
                           earlier_attempts=len(found), **values)


def join(journey: Journey, visitor: dict[str, Any], agree: bool, address: str | None) -> str:
    """Answer the consent question for a visitor: the session row is written now, in state
    ``instructions`` (agreed) or ``declined``; its id.

    ``visitor`` holds the link's ``pid`` (pseudonymised), ``study`` and ``session``. The
    same attempt, joined meanwhile in another browser, returns to its session; a new
    session from an address over the per-address limit is refused (429).
    """
    key, study_id, prolific_session_id = (visitor.get("pid"), visitor.get("study"),
                                          visitor.get("session"))
    address_key = journey.pseudonym("address", address) if address else None
    design = journey.design

    def store(connection: Connection) -> str:
        return open_attempt(
            journey, connection, key, study_id, prolific_session_id,
            refusal=lambda: journey.session_limit.refusal(connection, address_key),
            preview=False, state="instructions" if agree else "declined",
            address_key=address_key,
            consent_version=design.consent_version if agree else None)

    return written_once(lambda: journey.writes.run(store))


def written_once(write: Callable[[], str]) -> str:
    """``write()`` (a transaction that runs :func:`open_attempt`), run again when another
    server wrote the same attempt, or another attempt of its PROLIFIC_PID, at the same time
    (a unique constraint refused this one's row: the next run sees the other's)."""
    for _ in range(_RACES - 1):
        try:
            return write()
        except IntegrityError:
            continue
    return write()
