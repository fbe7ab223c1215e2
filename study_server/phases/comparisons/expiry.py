"""Abandoned sessions: a session comparing pairs with no activity for the design's
``abandon_after_minutes`` is marked ``abandoned`` when a new participant's pairs are
assigned. Its unanswered comparisons stop counting for balanced assignment for good (what it
answered still counts), so a participant who comes back later cannot take a slot that was
given to someone else: they get the early completion code, with their answers kept.
"""

from __future__ import annotations

import functools

from sqlalchemy import Connection, Update, bindparam

from study_server.storage.db import now_iso
from study_server.storage.tables import sessions

__all__ = ["expire_abandoned"]


@functools.cache
def _expire() -> Update:
    """The marking statement (built once)."""
    return (sessions.update()
            .where(sessions.c.state == "comparing", sessions.c.preview.is_(False),
                   sessions.c.updated_at < bindparam("cutoff"))
            .values(state="abandoned"))


def expire_abandoned(connection: Connection, abandon_after_minutes: float) -> int:
    """Mark comparing sessions idle for ``abandon_after_minutes`` ``abandoned`` (inside the
    caller's write transaction); how many were."""
    cutoff = now_iso(-60.0 * abandon_after_minutes)
    return connection.execute(_expire(), {"cutoff": cutoff}).rowcount
