"""How many sessions each Prolific ID started: the flag every export carries.

One PROLIFIC_PID may start several sessions (one per ``STUDY_ID`` and ``SESSION_ID``: an
attempt, each its own participant; :mod:`study_server.services.joining`). Every export of
what participants gave (the answers, the stories, the plays) says of each row how many
attempts its PROLIFIC_PID made, ``prolific_attempts``: 1 as a rule, more for a row from a
repeated Prolific ID, none without a PROLIFIC_PID.
"""

from __future__ import annotations

from sqlalchemy import Subquery, func, select

from study_server.storage.tables import sessions

__all__ = ["prolific_attempt_counts"]


def prolific_attempt_counts() -> Subquery:
    """Sessions per pseudonymised PROLIFIC_PID, ``prolific_attempts(prolific_key,
    attempts)``: join it on ``sessions.prolific_key`` (outer: a session without one has
    none)."""
    return (select(sessions.c.prolific_key, func.count().label("attempts"))
            .where(sessions.c.prolific_key.is_not(None))
            .group_by(sessions.c.prolific_key).subquery("prolific_attempts"))
