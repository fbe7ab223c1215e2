"""A participant's journey, kept on the server: consent -> instructions -> each phase of the
design in order (:mod:`study_server.phases`; the paper's is the comparisons, state
``comparing``) -> completed, or ended early (with its own completion code), or consent
declined.

Every step is one write that reads the session, checks the step is allowed from its state,
and writes; nothing is acknowledged before it is committed. Under load the steps of several
requests are committed in one transaction (:mod:`study_server.group_commit`), each in its
own savepoint, so each still succeeds or is refused alone. A request that is not allowed
raises :class:`Refused` (an HTTP status and a message) and changes nothing. An answer is
accepted only after both replays of its comparison were reported ended, and an end only for
the current comparison once the server's clock allows it (:mod:`study_server.playback`);
sending the same answer again is acknowledged without storing it twice, a different one is
refused.

A visitor has no session row until they answer the consent question: see
:mod:`study_server.joining`.
"""

from __future__ import annotations

import functools
import hashlib
import hmac
import random
import secrets
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple, TypeVar

from sqlalchemy import Connection, Engine, Insert, Row, Select, Update, bindparam, func, select
from sqlalchemy.exc import IntegrityError

from analysis.answers_schema import RAW_ANSWERS
from study_server.assignment import assign
from study_server.db import now_iso, read_transaction, write_transaction
from study_server.design import StudyDesign
from study_server.driver_statements import DriverStatement
from study_server.expiry import expire_abandoned
from study_server.group_commit import GroupCommit
from study_server.joining import insert_session, resume, returning
from study_server.limits import SessionLimit
from study_server.phases import Phase, load_phase
from study_server.playback import PlaybackError, check_end, replay_seconds, watch_seconds_value
from study_server.refusal import Refused
from study_server.schema import answers, comparisons, sessions
from study_server.stimuli import Stimulus

__all__ = ["Journey", "Refused", "unblind"]

T = TypeVar("T")


def unblind(answer: str, quixote_position: int) -> str:
    """The button pressed (first/second/both) -> the choice (quixote/other/both)."""
    if answer not in RAW_ANSWERS:
        raise ValueError(f"answer {answer!r} is not one of {RAW_ANSWERS!r}")
    if answer == "both":
        return "both"
    return "quixote" if (answer == "first") == (quixote_position == 1) else "other"


@dataclass(frozen=True)
class Journey:
    """The study's participant state machine over one database."""

    design: StudyDesign
    stimuli: dict[tuple[str, str], Stimulus]
    engine: Engine
    pseudonym_key: bytes
    """Key of the keyed hash that pseudonymises PROLIFIC_PID."""
    session_limit: SessionLimit = SessionLimit()
    """How many new sessions one address may start (default: no limit)."""
    writes: GroupCommit = field(init=False, repr=False, compare=False)
    """Commits the steps' writes, several requests' in one transaction under load."""
    phases: tuple[Phase, ...] = field(init=False, repr=False, compare=False)
    """The design's phases, in order."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "writes", GroupCommit(self.engine))
        object.__setattr__(self, "phases", tuple(map(load_phase, self.design.phases)))

    def _write(self, step: Callable[[Connection], T]) -> T:
        """Run ``step`` in a write transaction; its result once committed."""
        return self.writes.run(step)

    def pseudonym(self, kind: str, value: str) -> str:
        """A keyed hash of ``value``: stable for one key, useless without it."""
        message = f"{kind}:{value}".encode()
        return hmac.new(self.pseudonym_key, message, hashlib.sha256).hexdigest()

    # -- entering -------------------------------------------------------------------------
    def enter(self, prolific_pid: str | None = None, study_id: str | None = None,
              prolific_session_id: str | None = None, preview: bool = False) -> str:
        """A session row written at once, before consent (the researcher's preview; a
        participant's is written at consent, by :func:`study_server.joining.join`): the
        PROLIFIC_PID's own session when :func:`study_server.joining.resume` allows, else a
        new one."""
        key = self.pseudonym("prolific", prolific_pid) if prolific_pid else None
        try:
            with write_transaction(self.engine) as connection:
                if key is not None:
                    found = connection.execute(
                        select(sessions).where(sessions.c.prolific_key == key)).first()
                    if found is not None:
                        return resume(found, study_id, prolific_session_id)
                return insert_session(self, connection, key, study_id, prolific_session_id,
                                      preview=preview, state="consent")
        except IntegrityError:  # the same PROLIFIC_PID arrived twice at once
            return returning(self, key, study_id, prolific_session_id)

    def exists(self, session_id: str) -> bool:
        """Whether ``session_id`` names a session."""
        with read_transaction(self.engine) as connection:
            return connection.scalar(
                select(func.count()).where(sessions.c.id == session_id)) == 1

    def prolific_key(self, session_id: str) -> str | None:
        """The pseudonymised PROLIFIC_PID of a session (None: none, or no such session)."""
        with read_transaction(self.engine) as connection:
            return connection.scalar(
                select(sessions.c.prolific_key).where(sessions.c.id == session_id))

    # -- reading --------------------------------------------------------------------------
    def state(self, session_id: str) -> dict[str, Any]:
        """Where the participant is (no agent, condition or hash: participants see this):
        the journey's keys and each phase's own (its ``status``)."""
        details: dict[str, Any] = {}
        with read_transaction(self.engine) as connection:
            session = self._session(connection, session_id, lock=False)
            for phase in self.phases:
                details.update(phase.status(self, connection, session))
        code = {"completed": self.design.completion_code, "ended_early": self.design.early_code,
                "abandoned": self.design.early_code}.get(session.state)
        return {
            "state": session.state,
            "preview": bool(session.preview),
            "phase": next((p.name for p in self.phases if p.state == session.state), None),
            "phases": list(self.design.phases),
            **details,
            "code": code,
            "redirect": self.design.completion_url(code) if code else None,
        }

    def comparison_status(self, connection: Connection, session: Row) -> dict[str, Any]:
        """The comparisons phase's part of :meth:`state`."""
        rows = self._comparisons(connection, session.id)
        current = next((row for row in rows if row.answer is None), None)
        comparing = session.state == "comparing" and current is not None
        return {
            "comparison": current.token if comparing else None,
            "index": current.position if comparing else None,
            "total": len(rows) or len(self.design.conditions),
            "answered": sum(1 for row in rows if row.answer is not None),
        }

    def comparison(self, session_id: str, token: str) -> dict[str, Any]:
        """A comparison's blinded payload: the two redacted replays and the question.

        Only the first showing writes (its time), and only the current comparison can be
        shown for the first time; every later showing is a read.
        """
        def show(connection: Connection) -> Row:
            session = self._session(connection, session_id)
            rows = self._comparisons(connection, session_id)
            row = self._owned(connection, session, token, rows)
            if row.shown_at is None:
                self._require(session, "comparing")
                current = next(r for r in rows if r.answer is None)
                if current.token != token:
                    raise Refused(409, f"comparison {row.position} is not the current one; "
                                       f"comparison {current.position} is")
                connection.execute(comparisons.update().where(
                    comparisons.c.token == token).values(shown_at=now_iso()))
                self._set(connection, session_id)
            return row

        with read_transaction(self.engine) as connection:
            row = self._owned(connection, self._session(connection, session_id, lock=False),
                              token)
        if row.shown_at is None:
            row = self._write(show)
        quixote = self.stimuli[(self.design.focal_agent, row.condition)]
        other = self.stimuli[(row.other_agent, row.condition)]
        shown = (quixote, other) if row.quixote_position == 1 else (other, quixote)
        return {
            "comparison": token,
            "index": row.position,
            "total": len(self.design.conditions),
            "question": self.design.question,
            "labels": dict(self.design.answer_labels),
            "stimulus": {"layout": self.design.layout, "speed": self.design.playback_speed,
                         "captions": self.design.captions, "rewatch": self.design.rewatch,
                         "step_counter": self.design.step_counter},
            "replays": [stimulus.view for stimulus in shown],
            "ended": [row.first_ended_at is not None, row.second_ended_at is not None],
            "answer": row.answer,
        }

    # -- steps ----------------------------------------------------------------------------
    def consent(self, session_id: str, agree: bool) -> None:
        """consent -> instructions (agreed) or declined."""
        def store(connection: Connection) -> None:
            session = self._session(connection, session_id)
            self._require(session, "consent")
            self._set(connection, session_id, state="instructions" if agree else "declined",
                      consent_version=self.design.consent_version if agree else None)

        self._write(store)

    def begin(self, session_id: str) -> None:
        """instructions -> the design's first phase (entered now, under the lock)."""
        def store(connection: Connection) -> None:
            session = self._session(connection, session_id)
            self._require(session, "instructions")
            self._enter(connection, session, self.phases[0])

        self._write(store)

    def assign_comparisons(self, connection: Connection, session: Row) -> None:
        """Entering the comparisons phase: the pairs are assigned now, under the lock (after
        abandoned sessions have released their slots)."""
        if not session.preview:
            expire_abandoned(connection, self.design)
        chosen = assign(connection, self.design, random.SystemRandom(),
                        preview=bool(session.preview))
        for position, pair in enumerate(chosen, start=1):
            quixote = self.stimuli[(self.design.focal_agent, pair.condition)].sha256
            other = self.stimuli[(pair.other_agent, pair.condition)].sha256
            first, second = (quixote, other) if pair.quixote_position == 1 else (
                other, quixote)
            connection.execute(comparisons.insert().values(
                token=secrets.token_urlsafe(16), session_id=session.id, position=position,
                condition=pair.condition, other_agent=pair.other_agent,
                quixote_position=pair.quixote_position, first_sha256=first,
                second_sha256=second))

    def replay_ended(self, session_id: str, token: str, replay: Any,
                     watch_seconds: Any) -> list[bool]:
        """Record that replay 1 or 2 of the current comparison played to the end, after
        ``watch_seconds`` by the client's clock; refused when the server's clock says it
        cannot have (:func:`study_server.playback.check_end`)."""
        if isinstance(replay, bool) or not isinstance(replay, int) or replay not in (1, 2):
            raise Refused(400, f"replay {replay!r} is not valid; expected 1 or 2")
        try:
            claimed = watch_seconds_value(watch_seconds)
        except PlaybackError as error:
            raise Refused(error.status, error.message) from None
        side = "first" if replay == 1 else "second"

        def store(connection: Connection) -> list[bool]:
            session = self._session(connection, session_id)
            rows = self._comparisons(connection, session_id)
            row = self._owned(connection, session, token, rows)
            self._require(session, "comparing")
            current = next(r for r in rows if r.answer is None)
            if current.token != token:
                raise Refused(409, f"comparison {row.position} is not the current one; "
                                   f"comparison {current.position} is")
            now = now_iso()
            could_start = (row.first_ended_at if replay == 2
                           and self.design.layout == "sequential" else row.shown_at)
            agent = (self.design.focal_agent if row.quixote_position == replay
                     else row.other_agent)
            speed = self.design.playback_speed
            length = replay_seconds(self.stimuli[(agent, row.condition)].view, speed)
            try:  # a repeated report is checked too, though only the first is stored
                report = check_end(replay, length, could_start, now, claimed, speed)
            except PlaybackError as error:
                raise Refused(error.status, error.message) from None
            if getattr(row, f"{side}_ended_at") is None:
                connection.execute(comparisons.update().where(comparisons.c.token == token)
                                   .values({f"{side}_ended_at": now,
                                            f"{side}_watch_seconds": report.watch_seconds,
                                            f"{side}_server_seconds": report.server_seconds}))
                self._set(connection, session_id)
            ended = {"first": row.first_ended_at is not None,
                     "second": row.second_ended_at is not None, side: True}
            return [ended["first"], ended["second"]]

        return self._write(store)

    def answer(self, session_id: str, token: str, answer: Any) -> dict[str, Any]:
        """Store the answer to a comparison (committed before this returns)."""
        if answer not in RAW_ANSWERS:
            raise Refused(400, f"answer {answer!r} is not valid; expected one of "
                               + ", ".join(RAW_ANSWERS))
        def store(connection: Connection) -> dict[str, Any]:
            session = self._session(connection, session_id)
            rows = self._comparisons(connection, session_id)
            row = self._owned(connection, session, token, rows)
            if row.answer is not None:
                if row.answer != answer:
                    raise Refused(409, f"comparison already answered {row.answer!r}; a "
                                       f"different answer {answer!r} is refused")
                return {"stored": True, "repeated": True, "done": session.state != "comparing"}
            self._require(session, "comparing")
            pending = [r for r in rows if r.answer is None]
            if pending[0].token != token:
                raise Refused(409, "this comparison is not the current one; answer "
                                   f"comparison {pending[0].position} first")
            if row.first_ended_at is None or row.second_ended_at is None:
                missing = 1 if row.first_ended_at is None else 2
                raise Refused(409, "both replays must play to the end before answering "
                                   f"(replay {missing} has not)")
            design = self.design
            connection.execute(_statements().insert_answer, dict(
                id=uuid.uuid4().hex, comparison_token=token, answer=answer,
                choice=unblind(answer, row.quixote_position), answered_at=now_iso(),
                design_sha256=design.sha256, consent_version=session.consent_version,
                assignment=design.assignment, stimulus_layout=design.layout,
                playback_speed=design.playback_speed, captions=design.captions,
                rewatch=design.rewatch, step_counter=design.step_counter))
            done = len(pending) == 1
            if done:
                self.advance(connection, session)
            else:
                self._set(connection, session_id)
            return {"stored": True, "repeated": False, "done": done}

        return self._write(store)

    def leave(self, session_id: str) -> None:
        """End the study early: what was given counts; the early code is shown."""
        def store(connection: Connection) -> None:
            session = self._session(connection, session_id)
            self._require(session, "instructions", *(p.state for p in self.phases))
            self._set(connection, session_id, state="ended_early")

        self._write(store)

    # -- phases ---------------------------------------------------------------------------
    def step(self, session_id: str, run: Callable[[Connection, Row], T]) -> T:
        """A phase's write step: ``run(connection, session)`` with the session row locked
        (in another thread, under load), committed before its result is returned; a
        :class:`Refused` changes nothing."""
        return self._write(lambda connection: run(
            connection, self._session(connection, session_id)))

    def read(self, session_id: str, run: Callable[[Connection, Row], T]) -> T:
        """A phase's read: ``run(connection, session)`` on one consistent snapshot."""
        with read_transaction(self.engine) as connection:
            return run(connection, self._session(connection, session_id, lock=False))

    def require_phase(self, session: Row, name: str) -> None:
        """Refuse (409) unless the participant is in the design's phase ``name``."""
        states = [phase.state for phase in self.phases if phase.name == name]
        if not states:
            raise Refused(409, f"this study has no {name!r} phase; its phases are "
                               + ", ".join(self.design.phases))
        self._require(session, *states)

    def touch(self, connection: Connection, session_id: str) -> None:
        """Mark the session active now (it is not abandoned while the participant works)."""
        self._set(connection, session_id)

    def advance(self, connection: Connection, session: Row) -> bool:
        """Leave the participant's current phase: enter the next one, or complete the
        study (returns whether it is completed)."""
        states = [phase.state for phase in self.phases]
        if session.state not in states:
            raise Refused(409, f"not allowed in state {session.state!r}; expected one of "
                               "the study's phases")
        following = states.index(session.state) + 1
        if following < len(self.phases):
            self._enter(connection, session, self.phases[following])
            return False
        self._set(connection, session.id, state="completed")
        return True

    def _enter(self, connection: Connection, session: Row, phase: Phase) -> None:
        phase.enter(self, connection, session)
        self._set(connection, session.id, state=phase.state)

    # -- helpers --------------------------------------------------------------------------
    @staticmethod
    def _session(connection: Connection, session_id: str, lock: bool = True) -> Any:
        query = _statements().session_locked if lock else _statements().session
        row = query.first(connection, {"session_id": session_id})
        if row is None:
            raise Refused(404, "unknown session; start again from the study link")
        return row

    @staticmethod
    def _comparisons(connection: Connection, session_id: str) -> list[Row]:
        return list(connection.execute(_statements().session_comparisons,
                                       {"session_id": session_id}))

    @staticmethod
    def _owned(connection: Connection, session: Row, token: Any,
               known: list[Row] | None = None) -> Row:
        """The comparison ``token`` of ``session`` (looked up in ``known`` rows first)."""
        if not isinstance(token, str) or not 1 <= len(token) <= 64:
            raise Refused(400, f"comparison token {token!r} is not valid")
        row = next((r for r in known or () if r.token == token), None)
        if row is None:
            row = connection.execute(_statements().comparison, {"token": token}).first()
        if row is None:
            raise Refused(404, f"unknown comparison {token!r}")
        if row.session_id != session.id:
            raise Refused(403, f"comparison {token!r} belongs to another participant")
        return row

    @staticmethod
    def _require(session: Row, *states: str) -> None:
        if session.state not in states:
            raise Refused(409, f"not allowed in state {session.state!r}; expected "
                               + " or ".join(repr(s) for s in states))

    @staticmethod
    def _set(connection: Connection, session_id: str, **values: Any) -> None:
        connection.execute(_session_update(tuple(sorted(values))),
                           {"session_id": session_id, "updated_at": now_iso(), **values})


class _Statements(NamedTuple):
    session: DriverStatement
    session_locked: DriverStatement
    session_comparisons: Select
    comparison: Select
    insert_answer: Insert


@functools.cache
def _session_update(names: tuple[str, ...]) -> Update:
    """``UPDATE sessions SET updated_at, <names> WHERE id = :session_id``, built once."""
    return sessions.update().where(sessions.c.id == bindparam("session_id")).values(
        {name: bindparam(name) for name in ("updated_at", *names)})


@functools.cache
def _statements() -> _Statements:
    """The journey's queries, built once (building a Core statement costs more than running
    it on SQLite)."""
    with_answer = select(comparisons, answers.c.answer).outerjoin(
        answers, answers.c.comparison_token == comparisons.c.token)
    session = select(sessions).where(sessions.c.id == bindparam("session_id"))
    return _Statements(
        session=DriverStatement(session),
        session_locked=DriverStatement(session.with_for_update()),
        session_comparisons=with_answer.where(
            comparisons.c.session_id == bindparam("session_id"))
        .order_by(comparisons.c.position),
        comparison=with_answer.where(comparisons.c.token == bindparam("token")),
        insert_answer=answers.insert(),
    )
