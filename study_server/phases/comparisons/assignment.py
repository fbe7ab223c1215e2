"""Which pairs a participant sees: the conditions' order, the comparison agent and Quixote's
position in each pair.

``random`` is the paper's design: a fair coin for the agent and for the order. ``balanced``
gives each condition the least-filled comparison agent, then, within that agent, the
least-filled position of Quixote (ties broken at random). A comparison is counted when it
was answered, or when its session is still in progress and was active within the design's
``abandon_after_minutes``; preview sessions never count. Counting and assigning happen in
one transaction that locks what it counts: the caller's ``BEGIN IMMEDIATE`` on SQLite, and
``SELECT ... FOR UPDATE`` of the ``assignment_lock`` row here (on PostgreSQL; SQLite
ignores it).
"""

from __future__ import annotations

import random
from collections import Counter
from dataclasses import dataclass

from sqlalchemy import Connection, and_, or_, select

from study_server.design import StudyDesign
from study_server.journey_states import ACTIVE_STATES
from study_server.phases.comparisons.storage import answers, comparisons
from study_server.storage.db import now_iso
from study_server.storage.tables import assignment_lock, sessions

__all__ = ["Assignment", "assign", "assigned_counts"]


@dataclass(frozen=True)
class Assignment:
    """One comparison to show: a condition, the other agent, and Quixote's place (1 or 2)."""

    condition: str
    other_agent: str
    quixote_position: int


def assigned_counts(connection: Connection, design: StudyDesign) -> Counter:
    """``{(condition, other_agent, quixote_position): n}`` over the comparisons that count."""
    cutoff = now_iso(-60.0 * design.abandon_after_minutes)
    counted = or_(
        answers.c.id.is_not(None),
        and_(sessions.c.state.in_(ACTIVE_STATES), sessions.c.updated_at >= cutoff),
    )
    query = (
        select(comparisons.c.condition, comparisons.c.other_agent,
               comparisons.c.quixote_position)
        .select_from(comparisons.join(sessions, comparisons.c.session_id == sessions.c.id)
                     .outerjoin(answers, answers.c.comparison_token == comparisons.c.token))
        .where(sessions.c.preview.is_(False), counted)
    )
    return Counter(tuple(row) for row in connection.execute(query))


def _positions(design: StudyDesign) -> tuple[int, ...]:
    return {"focal_first": (1,), "focal_second": (2,)}.get(design.pair_order, (1, 2))


def _least_filled(options, count, rng: random.Random):
    low = min(count(option) for option in options)
    return rng.choice([option for option in options if count(option) == low])


def assign(connection: Connection, design: StudyDesign, rng: random.Random,
           preview: bool = False) -> list[Assignment]:
    """The comparisons for a new participant, in the order they will be shown.

    Must run inside the caller's write transaction. A preview gets a random assignment and
    neither locks nor counts.
    """
    conditions = list(design.conditions)
    if design.condition_order == "random":
        rng.shuffle(conditions)
    positions = _positions(design)
    if design.assignment == "random" or preview:
        return [Assignment(c, rng.choice(design.comparison_agents), rng.choice(positions))
                for c in conditions]
    connection.execute(select(assignment_lock.c.name).with_for_update())
    counts = assigned_counts(connection, design)
    chosen = []
    for condition in conditions:
        agent = _least_filled(
            design.comparison_agents,
            lambda a, c=condition: sum(counts[(c, a, p)] for p in (1, 2)), rng)
        position = _least_filled(positions, lambda p, c=condition, a=agent: counts[(c, a, p)],
                                 rng)
        chosen.append(Assignment(condition, agent, position))
    return chosen
