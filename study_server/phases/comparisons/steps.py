"""The comparisons phase's steps: the pairs assigned on arrival, a comparison shown, each
replay's end reported, and the answer.

Every step runs through the journey (:class:`~study_server.journey_states.PhaseJourney`): a
write with the session row locked, committed before it is acknowledged. An answer is
accepted only after both replays of its comparison were reported ended, and an end only for
the current comparison once the server's clock allows it (:mod:`.playback`); sending the
same answer again is acknowledged without storing it twice, a different one is refused.
"""

from __future__ import annotations

import functools
import random
import secrets
import uuid
from typing import Any, NamedTuple

from sqlalchemy import Connection, Row, bindparam, select

from analysis.answers_schema import RAW_ANSWERS
from study_server.journey_states import PhaseJourney
from study_server.phases.comparisons.assignment import assign
from study_server.phases.comparisons.expiry import expire_abandoned
from study_server.phases.comparisons.playback import (
    PlaybackError,
    check_end,
    replay_seconds,
    watch_seconds_value,
)
from study_server.phases.comparisons.storage import answers, comparisons
from study_server.services.refusal import Refused
from study_server.storage.db import now_iso
from study_server.storage.driver_statements import DriverStatement

__all__ = ["answer", "comparison", "enter", "replay_ended", "status", "unblind"]

_PHASE = "comparisons"


def unblind(answer: str, quixote_position: int) -> str:
    """The button pressed (first/second/both) -> the choice (quixote/other/both)."""
    if answer not in RAW_ANSWERS:
        raise ValueError(f"answer {answer!r} is not one of {RAW_ANSWERS!r}")
    if answer == "both":
        return "both"
    return "quixote" if (answer == "first") == (quixote_position == 1) else "other"


def enter(journey: PhaseJourney, connection: Connection, session: Row) -> None:
    """Entering the phase: the pairs are assigned now, under the lock (after abandoned
    sessions have released their slots)."""
    design = journey.design
    if not session.preview:
        expire_abandoned(connection, design.abandon_after_minutes)
    chosen = assign(connection, design, random.SystemRandom(), preview=bool(session.preview))
    for position, pair in enumerate(chosen, start=1):
        quixote = journey.stimuli[(design.focal_agent, pair.condition)].sha256
        other = journey.stimuli[(pair.other_agent, pair.condition)].sha256
        first, second = (quixote, other) if pair.quixote_position == 1 else (other, quixote)
        connection.execute(comparisons.insert().values(
            token=secrets.token_urlsafe(16), session_id=session.id, position=position,
            condition=pair.condition, other_agent=pair.other_agent,
            quixote_position=pair.quixote_position, first_sha256=first,
            second_sha256=second))


def status(journey: PhaseJourney, connection: Connection, session: Row) -> dict[str, Any]:
    """The phase's part of the participant's state."""
    rows = _comparisons(connection, session.id)
    current = next((row for row in rows if row.answer is None), None)
    comparing = session.state == "comparing" and current is not None
    return {
        "comparison": current.token if comparing else None,
        "index": current.position if comparing else None,
        "total": len(rows) or len(journey.design.conditions),
        "answered": sum(1 for row in rows if row.answer is not None),
    }


def comparison(journey: PhaseJourney, session_id: str, token: str) -> dict[str, Any]:
    """A comparison's blinded payload: the two redacted replays and the question.

    Only the first showing writes (its time), and only the current comparison can be shown
    for the first time; every later showing is a read.
    """
    def show(connection: Connection, session: Row) -> Row:
        rows = _comparisons(connection, session_id)
        row = _owned(connection, session, token, rows)
        if row.shown_at is None:
            journey.require_phase(session, _PHASE)
            current = next(r for r in rows if r.answer is None)
            if current.token != token:
                raise Refused(409, f"comparison {row.position} is not the current one; "
                                   f"comparison {current.position} is")
            connection.execute(comparisons.update().where(
                comparisons.c.token == token).values(shown_at=now_iso()))
            journey.touch(connection, session_id)
        return row

    row = journey.read(session_id, lambda connection, session: _owned(connection, session,
                                                                       token))
    if row.shown_at is None:
        row = journey.step(session_id, show)
    design = journey.design
    quixote = journey.stimuli[(design.focal_agent, row.condition)]
    other = journey.stimuli[(row.other_agent, row.condition)]
    shown = (quixote, other) if row.quixote_position == 1 else (other, quixote)
    return {
        "comparison": token,
        "index": row.position,
        "total": len(design.conditions),
        "question": design.question,
        "labels": dict(design.answer_labels),
        "stimulus": {"layout": design.layout, "speed": design.playback_speed,
                     "captions": design.captions, "rewatch": design.rewatch,
                     "step_counter": design.step_counter},
        "replays": [stimulus.view for stimulus in shown],
        "ended": [row.first_ended_at is not None, row.second_ended_at is not None],
        "answer": row.answer,
    }


def replay_ended(journey: PhaseJourney, session_id: str, token: str, replay: Any,
                 watch_seconds: Any) -> list[bool]:
    """Record that replay 1 or 2 of the current comparison played to the end, after
    ``watch_seconds`` by the client's clock; refused when the server's clock says it cannot
    have (:func:`.playback.check_end`)."""
    if isinstance(replay, bool) or not isinstance(replay, int) or replay not in (1, 2):
        raise Refused(400, f"replay {replay!r} is not valid; expected 1 or 2")
    try:
        claimed = watch_seconds_value(watch_seconds)
    except PlaybackError as error:
        raise Refused(error.status, error.message) from None
    side = "first" if replay == 1 else "second"
    design = journey.design

    def store(connection: Connection, session: Row) -> list[bool]:
        rows = _comparisons(connection, session_id)
        row = _owned(connection, session, token, rows)
        journey.require_phase(session, _PHASE)
        current = next(r for r in rows if r.answer is None)
        if current.token != token:
            raise Refused(409, f"comparison {row.position} is not the current one; "
                               f"comparison {current.position} is")
        now = now_iso()
        could_start = (row.first_ended_at if replay == 2
                       and design.layout == "sequential" else row.shown_at)
        agent = design.focal_agent if row.quixote_position == replay else row.other_agent
        speed = design.playback_speed
        length = replay_seconds(journey.stimuli[(agent, row.condition)].view, speed)
        try:  # a repeated report is checked too, though only the first is stored
            report = check_end(replay, length, could_start, now, claimed, speed)
        except PlaybackError as error:
            raise Refused(error.status, error.message) from None
        if getattr(row, f"{side}_ended_at") is None:
            connection.execute(comparisons.update().where(comparisons.c.token == token)
                               .values({f"{side}_ended_at": now,
                                        f"{side}_watch_seconds": report.watch_seconds,
                                        f"{side}_server_seconds": report.server_seconds}))
            journey.keep_active(connection, session)
        ended = {"first": row.first_ended_at is not None,
                 "second": row.second_ended_at is not None, side: True}
        return [ended["first"], ended["second"]]

    return journey.step(session_id, store)


def answer(journey: PhaseJourney, session_id: str, token: str, given: Any) -> dict[str, Any]:
    """Store the answer ``given`` to a comparison (committed before this returns)."""
    if given not in RAW_ANSWERS:
        raise Refused(400, f"answer {given!r} is not valid; expected one of "
                           + ", ".join(RAW_ANSWERS))
    design = journey.design

    def store(connection: Connection, session: Row) -> dict[str, Any]:
        rows = _comparisons(connection, session_id)
        row = _owned(connection, session, token, rows)
        if row.answer is not None:
            if row.answer != given:
                raise Refused(409, f"comparison already answered {row.answer!r}; a "
                                   f"different answer {given!r} is refused")
            return {"stored": True, "repeated": True, "done": session.state != "comparing"}
        journey.require_phase(session, _PHASE)
        pending = [r for r in rows if r.answer is None]
        if pending[0].token != token:
            raise Refused(409, "this comparison is not the current one; answer "
                               f"comparison {pending[0].position} first")
        if row.first_ended_at is None or row.second_ended_at is None:
            missing = 1 if row.first_ended_at is None else 2
            raise Refused(409, "both replays must play to the end before answering "
                               f"(replay {missing} has not)")
        _statements().insert_answer.run(connection, dict(
            id=uuid.uuid4().hex, comparison_token=token, answer=given,
            choice=unblind(given, row.quixote_position), answered_at=now_iso(),
            design_sha256=design.sha256, consent_version=session.consent_version,
            assignment=design.assignment, stimulus_layout=design.layout,
            playback_speed=design.playback_speed, captions=design.captions,
            rewatch=design.rewatch, step_counter=design.step_counter))
        done = len(pending) == 1
        if done:
            journey.advance(connection, session)
        else:
            journey.keep_active(connection, session)
        return {"stored": True, "repeated": False, "done": done}

    return journey.step(session_id, store)


def _comparisons(connection: Connection, session_id: str) -> list[Row]:
    return _statements().session_comparisons.all(connection, {"session_id": session_id})


def _owned(connection: Connection, session: Row, token: Any,
           known: list[Row] | None = None) -> Row:
    """The comparison ``token`` of ``session`` (looked up in ``known`` rows first)."""
    if not isinstance(token, str) or not 1 <= len(token) <= 64:
        raise Refused(400, f"comparison token {token!r} is not valid")
    row = next((r for r in known or () if r.token == token), None)
    if row is None:
        row = _statements().comparison.first(connection, {"token": token})
    if row is None:
        raise Refused(404, f"unknown comparison {token!r}")
    if row.session_id != session.id:
        raise Refused(403, f"comparison {token!r} belongs to another participant")
    return row


class _Statements(NamedTuple):
    session_comparisons: DriverStatement
    comparison: DriverStatement
    insert_answer: DriverStatement


@functools.cache
def _statements() -> _Statements:
    """The phase's queries, built once and run on the driver (building a Core statement, and
    SQLAlchemy's execution of it, cost more than running it on SQLite)."""
    with_answer = select(comparisons, answers.c.answer).outerjoin(
        answers, answers.c.comparison_token == comparisons.c.token)
    return _Statements(
        session_comparisons=DriverStatement(with_answer.where(
            comparisons.c.session_id == bindparam("session_id"))
            .order_by(comparisons.c.position)),
        comparison=DriverStatement(with_answer.where(comparisons.c.token == bindparam("token"))),
        insert_answer=DriverStatement(answers.insert().values(
            {column.key: bindparam(column.key) for column in answers.columns})),
    )
