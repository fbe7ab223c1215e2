"""A participant's journey, kept on the server: consent -> instructions -> each phase of the
design in order (:mod:`study_server.phases`; the paper's is the comparisons, state
``comparing``) -> completed, or ended early (with its own completion code), or consent
declined (the states: :mod:`study_server.journey_states`).

Every step is one write that reads the session, checks the step is allowed from its state,
and writes; nothing is acknowledged before it is committed. Under load the steps of several
requests are committed in one transaction (:mod:`study_server.storage.group_commit`), each
in its own savepoint, so each still succeeds or is refused alone. A request that is not
allowed raises :class:`Refused` (an HTTP status and a message) and changes nothing. Each
phase's own steps (the comparisons' answers, the writing's drafts, the play's moves) are in
its package, run through :meth:`Journey.step` and :meth:`Journey.read`.

A visitor has no session row until they answer the consent question: see
:mod:`study_server.services.joining`.
"""

from __future__ import annotations

import functools
import hashlib
import hmac
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import import_module
from types import ModuleType
from typing import Any, NamedTuple, TypeVar

from sqlalchemy import Connection, Engine, Row, bindparam, func, select

from study_server.design import StudyDesign
from study_server.journey_states import Phase
from study_server.phases.registry import load_phase
from study_server.services.joining import open_attempt, written_once
from study_server.services.limits import SessionLimit
from study_server.services.refusal import Refused
from study_server.storage.db import now_iso, read_transaction, write_transaction
from study_server.storage.driver_statements import DriverStatement
from study_server.storage.group_commit import GroupCommit
from study_server.storage.tables import sessions

__all__ = ["ACTIVE_MARK_SECONDS", "Journey", "Refused"]

T = TypeVar("T")

ACTIVE_MARK_SECONDS = 60.0
"""How stale a session's ``updated_at`` may be before a step marks it active again
(:meth:`Journey.keep_active`; at most a tenth of the design's ``abandon_after_minutes``), so
a participant answering or playing does not write the session row at every step."""


@dataclass(frozen=True)
class Journey:
    """The study's participant state machine over one database."""

    design: StudyDesign
    stimuli: dict[tuple[str, str], Any]
    """The replays the study shows, by ``(agent, condition)`` (the comparisons phase's
    :class:`~study_server.phases.comparisons.stimuli.Stimulus`)."""
    engine: Engine
    pseudonym_key: bytes
    """Key of the keyed hash that pseudonymises PROLIFIC_PID."""
    session_limit: SessionLimit = SessionLimit()
    """How many new sessions one address may start (default: no limit)."""
    writes: GroupCommit = field(init=False, repr=False, compare=False)
    """Commits the steps' writes, several requests' in one transaction under load."""
    phases: tuple[Phase, ...] = field(init=False, repr=False, compare=False)
    """The design's phases, in order."""
    steps: tuple[ModuleType, ...] = field(init=False, repr=False, compare=False)
    """Each phase's ``steps`` module (its ``enter`` and ``status``), in the same order."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "writes", GroupCommit(self.engine))
        object.__setattr__(self, "phases", tuple(map(load_phase, self.design.phases)))
        object.__setattr__(self, "steps", tuple(
            import_module(f"study_server.phases.{name}.steps") for name in self.design.phases))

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
        participant's is written at consent, by :func:`study_server.services.joining.join`):
        the session of exactly this Prolific attempt when there is one
        (:func:`study_server.services.joining.open_attempt`), else a new one."""
        key = self.pseudonym("prolific", prolific_pid) if prolific_pid else None

        def store() -> str:
            with write_transaction(self.engine) as connection:
                return open_attempt(self, connection, key, study_id, prolific_session_id,
                                    preview=preview, state="consent")

        return written_once(store)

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
            for steps in self.steps:
                details.update(steps.status(self, connection, session))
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

    def keep_active(self, connection: Connection, session: Row) -> None:
        """Mark the session active now unless it was marked so within the last
        :data:`ACTIVE_MARK_SECONDS`, or a tenth of the design's ``abandon_after_minutes`` if
        that is shorter (a step on the hot path then writes one row fewer)."""
        now = now_iso()
        within = min(ACTIVE_MARK_SECONDS, 6.0 * self.design.abandon_after_minutes)
        if session.updated_at < now_iso(-within) or session.updated_at > now:
            self._set(connection, session.id)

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
        self.steps[self.phases.index(phase)].enter(self, connection, session)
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
    def _require(session: Row, *states: str) -> None:
        if session.state not in states:
            raise Refused(409, f"not allowed in state {session.state!r}; expected "
                               + " or ".join(repr(s) for s in states))

    @staticmethod
    def _set(connection: Connection, session_id: str, **values: Any) -> None:
        _session_update(tuple(sorted(values))).run(
            connection, {"session_id": session_id, "updated_at": now_iso(), **values})


class _Statements(NamedTuple):
    session: DriverStatement
    session_locked: DriverStatement


@functools.cache
def _session_update(names: tuple[str, ...]) -> DriverStatement:
    """``UPDATE sessions SET updated_at, <names> WHERE id = :session_id``, built once."""
    return DriverStatement(sessions.update().where(sessions.c.id == bindparam("session_id"))
                           .values({name: bindparam(name) for name in ("updated_at", *names)}))


@functools.cache
def _statements() -> _Statements:
    """The journey's queries, built once (building a Core statement costs more than running
    it on SQLite)."""
    session = select(sessions).where(sessions.c.id == bindparam("session_id"))
    return _Statements(session=DriverStatement(session),
                       session_locked=DriverStatement(session.with_for_update()))
