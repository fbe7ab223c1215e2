"""Real people play the design's world: the server-authoritative play engine.

A participant's browser sends one step at a time, ``{"step": n, "action": label}``, where
``n`` is the client's step number (1, 2, ...) and ``label`` one of the world's action labels
without a place (``Move north``, ``Go inside``, ``Order food``, ...; the place of going
inside and going outside is the one the player is at). The world is the design's
(``study.world``, default Pharmacy World), and the server decides everything else:

- the step is applied with the world's transition (:meth:`agents.world.World.transition`);
  an uncertain action's outcome is the one the play's condition fixes in the world file
  (:meth:`agents.world.World.forced_outcome`), and the condition (C1-C3) is assigned by the
  server when the play starts, to the condition with the fewest plays so far (ties at
  random), so conditions stay balanced across players;
- a label that is not one of the world's is refused (400), and so is one that is not
  available where the player is (409: ``Request money`` in Pharmacy World's Pharmacy). An
  available action whose requirements do not hold is a step that changes nothing, as in the
  world's rules (it costs a step);
- a step is stored before it is acknowledged (in the study's group commit); a step number
  already stored with the same action is acknowledged again without storing it twice (a
  retried request), with another action it is refused (409), and a step number that skips
  ahead is refused (409);
- a step sooner than ``min_step_seconds`` after the one before (or after the play's start),
  by the server's clock, is refused (429, with ``retry_after``: the seconds to wait), so a
  play cannot go faster than a person acts; a retried step already stored is not timed;
- a play ends at the world's goal (stored as ``home``: every shipped world's goal is being
  home with something), at its step limit (``step_limit``: the bound on the steps of one
  play), or when the player gives up (``gave_up``); no step follows.

Nothing a client sends is stored when it is refused. The player never learns the condition.
What the player is shown is :mod:`.world_view`'s.
"""

from __future__ import annotations

import functools
import random
import secrets
from dataclasses import dataclass
from typing import Any, NamedTuple

from sqlalchemy import Connection, Row, bindparam, func, select

from agents.env import DEFAULT_STEP_LIMIT
from agents.world import World
from study_server.journey_states import PhaseJourney
from study_server.phases.play.storage import ENDINGS, play_steps, plays
from study_server.phases.play.world_view import (
    action_numbers,
    controls_view,
    decode_state,
    encode_state,
    map_view,
    outcome_slot,
    play_caption,
    state_view,
)
from study_server.services.refusal import Refused
from study_server.storage.db import elapsed_seconds, now_iso
from study_server.storage.driver_statements import DriverStatement
from study_server.storage.tables import assignment_lock

__all__ = ["ENDINGS", "PlayEngine"]


@dataclass(frozen=True)
class PlayEngine:
    """Plays of one study over its database, inside its participants' journey.

    ``journey`` (:class:`study_server.services.journey.Journey`) runs every write (its group commit,
    the session row locked), checks that the participant is at the play phase, and moves
    them on when the play ends, in the same transaction.
    """

    world: World
    """The design's world (:func:`study_server.phases.play.steps.world`)."""
    journey: PhaseJourney
    step_limit: int = DEFAULT_STEP_LIMIT
    min_step_seconds: float = 0.0
    """The least time between two steps (the design's ``play.min_step_seconds``)."""
    phase: str = "play"
    """The phase's name in the design."""

    @property
    def conditions(self) -> tuple[str, ...]:
        """The conditions a play may be assigned: the design's."""
        return tuple(self.journey.design.conditions)

    # -- what the player sees -------------------------------------------------------------
    @property
    def labels(self) -> dict[str, int]:
        """The labels a client may send (the world's, without a place) -> action numbers
        (:func:`~study_server.phases.play.world_view.action_numbers`, made once a world)."""
        return action_numbers(self.world)

    def map_view(self) -> dict[str, Any]:
        """The map in the participant replay's form (what the replay player draws)."""
        return map_view(self.world)

    def controls(self) -> dict[str, Any]:
        """The moves (label and step) and the labels of going inside and outside."""
        return controls_view(self.world)

    def state_view(self, state) -> dict[str, Any]:
        """Where the player is, what they carry, and the actions they may send here."""
        return state_view(self.world, state)

    def caption(self, label: str, changed: bool, outcome: str | None, after) -> str:
        """What happened, for the player (:func:`.world_view.play_caption`)."""
        return play_caption(self.world, label, changed, outcome, after)

    def _view(self, connection: Connection, play: Row) -> dict[str, Any]:
        """The play as its player sees it, with a frame per step for the drawing."""
        rows = connection.execute(select(play_steps).where(play_steps.c.play_id == play.id)
                                  .order_by(play_steps.c.step)).all()
        start = self.state_view(self.world.initial_state())
        frames = [{**start, "caption": None}]
        for row in rows:
            after = decode_state(self.world, row.world_state)
            frames.append({**self.state_view(after),
                           "caption": self.caption(row.action, row.changed, row.examination,
                                                   after)})
        return {"play": play.id, "steps": play.steps, "step_limit": play.step_limit,
                "min_step_seconds": self.min_step_seconds,
                "ended": play.state if play.state in ENDINGS else None,
                "state": self.state_view(decode_state(self.world, play.world_state)),
                "caption": frames[-1]["caption"], "frames": frames}

    # -- starting -------------------------------------------------------------------------
    def start(self, connection: Connection, session_id: str, preview: bool) -> Row:
        """The session's play, created (condition assigned, balanced) if it has none.

        Runs inside the caller's write transaction.
        """
        found = connection.execute(select(plays).where(plays.c.session_id == session_id)).first()
        if found is not None:
            return found
        condition = self._assign(connection, preview)
        now = now_iso()
        play_id = secrets.token_urlsafe(16)
        connection.execute(plays.insert().values(
            id=play_id, session_id=session_id, condition=condition, preview=preview,
            state="playing", steps=0, step_limit=self.step_limit,
            world_state=encode_state(self.world.initial_state()), started_at=now,
            updated_at=now, design_sha256=self.journey.design.sha256))
        return connection.execute(select(plays).where(plays.c.id == play_id)).one()

    def _assign(self, connection: Connection, preview: bool) -> str:
        """The condition with the fewest (non-preview) plays; ties at random."""
        rng = random.SystemRandom()
        if preview:
            return rng.choice(self.conditions)
        if connection.dialect.name == "postgresql":
            connection.execute(select(assignment_lock).with_for_update())
        counts = dict.fromkeys(self.conditions, 0)
        query = (select(plays.c.condition, func.count()).where(plays.c.preview.is_(False))
                 .group_by(plays.c.condition))
        for condition, n in connection.execute(query):
            if condition in counts:
                counts[condition] = n
        fewest = min(counts.values())
        return rng.choice([c for c, n in counts.items() if n == fewest])

    # -- reading --------------------------------------------------------------------------
    def current(self, connection: Connection, session_id: str) -> dict[str, Any] | None:
        """The session's play as the player sees it, or None before it started."""
        play = connection.execute(select(plays).where(plays.c.session_id == session_id)).first()
        if play is None:
            return None
        return self._view(connection, play)

    # -- steps ----------------------------------------------------------------------------
    def step(self, session_id: str, play_id: Any, number: Any, label: Any) -> dict[str, Any]:
        """Apply and store step ``number`` (``label``) of ``play_id``; its result."""
        if not isinstance(play_id, str) or not 1 <= len(play_id) <= 64:
            raise Refused(400, f"play {play_id!r} is not valid; expected the play's token")
        if isinstance(number, bool) or not isinstance(number, int) or number < 1:
            raise Refused(400, f"step {number!r} is not valid; expected the step's number, "
                               "an integer from 1")
        world = self.world
        if not isinstance(label, str) or label not in self.labels:
            raise Refused(400, f"action {label!r} is not an action of {world.name}; expected "
                               "one of " + ", ".join(repr(lab) for lab in self.labels))
        action = self.labels[label]

        def store(connection: Connection, session: Row) -> tuple[Any, Any, bool]:
            play = self._owned(connection, session_id, play_id)
            if number <= play.steps:
                stored = self._step(connection, play_id, number)
                before = self._before(connection, play_id, number)
                sent = world.action_label(action, world.action_place(before, action))
                if stored.action != sent:
                    raise Refused(409, f"step {number} is already stored as "
                                       f"{stored.action!r}; a different action {sent!r} is "
                                       "refused")
                return play, stored, True
            if play.state != "playing":
                raise Refused(409, f"the play has ended ({play.state}); no step may follow")
            self.journey.require_phase(session, self.phase)
            if number != play.steps + 1:
                raise Refused(409, f"step {number} is out of order; expected step "
                                   f"{play.steps + 1}")
            now = now_iso()
            self._paced(number, play.updated_at, now)
            before = decode_state(world, play.world_state)
            place = world.place_of(before)
            if action not in world.actions_at(place):
                where = (f"inside the {world.place_names[place]}" if place is not None
                         else "outside")
                raise Refused(409, f"{label!r} is not available {where}; available here: "
                              + ", ".join(world.action_label(a)
                                          for a in world.actions_at(place)))
            slot, outcome = outcome_slot(world, play.condition, before, action)
            after = world.transition(before, action, slot)
            row = {"play_id": play_id, "step": number,
                   "action": world.action_label(action, world.action_place(before, action)),
                   "examination": outcome, "changed": after != before,
                   "world_state": encode_state(after), "stored_at": now}
            statements = _statements()
            statements.insert_step.run(connection, row)
            ended = ("home" if world.is_terminal(after)
                     else "step_limit" if number >= play.step_limit else None)
            statements.update_play.run(connection, {
                "play_id": play_id, "steps": number, "world_state": row["world_state"],
                "updated_at": now, "state": ended or "playing",
                "ended_at": now if ended else None})
            self._moved_on(connection, session, ended)
            play = play._replace(steps=number, state=ended or "playing",
                                 world_state=row["world_state"])
            return play, _Record(row), False

        # The view is built here, after the commit, not in the writer that every step waits
        # for.
        play, stored, repeated = self.journey.step(session_id, store)
        return {**self._step_view(play, stored), "repeated": repeated}


    def _moved_on(self, connection: Connection, session: Row, ended: str | None) -> None:
        """The play ended: the journey goes on to its next phase (or the end). Else the
        session is marked active, at most once a minute (a step is the hot path)."""
        if ended:
            self.journey.advance(connection, session)
        else:
            self.journey.keep_active(connection, session)

    def give_up(self, session_id: str, play_id: Any) -> dict[str, Any]:
        """End the play as given up (a play already ended stays as it ended)."""
        if not isinstance(play_id, str) or not 1 <= len(play_id) <= 64:
            raise Refused(400, f"play {play_id!r} is not valid; expected the play's token")

        def store(connection: Connection, session: Row) -> dict[str, Any]:
            play = self._owned(connection, session_id, play_id)
            if play.state == "playing":
                self.journey.require_phase(session, self.phase)
                now = now_iso()
                connection.execute(plays.update().where(plays.c.id == play_id).values(
                    state="gave_up", ended_at=now, updated_at=now))
                self._moved_on(connection, session, "gave_up")
                return {"play": play_id, "ended": "gave_up", "steps": play.steps}
            return {"play": play_id, "ended": play.state, "steps": play.steps}

        return self.journey.step(session_id, store)

    # -- helpers --------------------------------------------------------------------------
    def _paced(self, number: int, previous: str, now: str) -> None:
        """Refuse (429) step ``number`` at ``now`` when it comes sooner than
        ``min_step_seconds`` after ``previous`` (the last step, or the play's start). A clock
        set back (``previous`` after ``now``) refuses nothing."""
        if self.min_step_seconds <= 0:
            return
        since = elapsed_seconds(previous, now)
        if 0 <= since < self.min_step_seconds:
            wait = round(self.min_step_seconds - since, 3) or 0.001
            before = "the play started" if number == 1 else f"step {number - 1}"
            raise Refused(429, f"step {number} came {since:.3f} s after {before}; a person "
                               f"takes at least {self.min_step_seconds:g} s a step: retry "
                               f"in {wait:g} s", retry_after=wait)

    def _step_view(self, play, step) -> dict[str, Any]:
        after = decode_state(self.world, step.world_state)
        return {"play": play.id, "step": step.step, "action": step.action,
                "changed": bool(step.changed),
                "caption": self.caption(step.action, bool(step.changed), step.examination,
                                        after),
                "state": self.state_view(after),
                "ended": (play.state if play.state in ENDINGS and step.step == play.steps
                          else None)}

    @staticmethod
    def _owned(connection: Connection, session_id: str, play_id: str) -> Any:
        play = _statements().play_locked.first(connection, {"id": play_id})
        if play is None:
            raise Refused(404, f"unknown play {play_id!r}")
        if play.session_id != session_id:
            raise Refused(403, f"play {play_id!r} belongs to another participant")
        return play

    @staticmethod
    def _step(connection: Connection, play_id: str, number: int) -> Any | None:
        if number < 1:
            return None
        return _statements().step.first(connection, {"play_id": play_id, "step": number})

    def _before(self, connection: Connection, play_id: str, number: int):
        previous = self._step(connection, play_id, number - 1)
        return (decode_state(self.world, previous.world_state) if previous
                else self.world.initial_state())


class _Statements(NamedTuple):
    play_locked: DriverStatement
    step: DriverStatement
    insert_step: DriverStatement
    update_play: DriverStatement


@functools.cache
def _statements() -> _Statements:
    """The step's statements, built once and run on the driver (SQLAlchemy's execution
    costs more than SQLite takes to run them)."""
    step_columns = ("play_id", "step", "action", "examination", "changed", "world_state",
                    "stored_at")
    return _Statements(
        play_locked=DriverStatement(
            select(plays).where(plays.c.id == bindparam("id")).with_for_update()),
        step=DriverStatement(select(play_steps).where(
            play_steps.c.play_id == bindparam("play_id"),
            play_steps.c.step == bindparam("step"))),
        insert_step=DriverStatement(play_steps.insert().values(
            {name: bindparam(name) for name in step_columns})),
        update_play=DriverStatement(plays.update().where(
            plays.c.id == bindparam("play_id")).values(
            {name: bindparam(name) for name in ("steps", "world_state", "updated_at",
                                                 "state", "ended_at")})),
    )


class _Record:
    """Attribute access to a mapping (a row written in this transaction)."""

    def __init__(self, values) -> None:
        self.__dict__.update(values)
