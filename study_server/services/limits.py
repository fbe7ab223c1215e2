"""The per-address limit on new study sessions.

A session row is written when a visitor answers the consent question; each one records a
keyed hash of the address it came from (never the address, never exported). One address may
start at most ``sessions`` new sessions within ``window_minutes``; the next is refused until
the oldest leaves the window. The count is read from the database, so every server process
of one study shares it. Behind a reverse proxy the address is the proxy's unless the server
is told to trust the proxy's ``X-Forwarded-For`` (``quixote serve --trusted-proxy``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from sqlalchemy import Connection, Select, bindparam, func, select

from study_server.storage.db import now_iso
from study_server.storage.tables import sessions

__all__ = ["DEFAULT_SESSIONS_PER_ADDRESS", "DEFAULT_WINDOW_MINUTES", "SessionLimit"]

DEFAULT_SESSIONS_PER_ADDRESS = 30
"""New sessions one address may start per window, by default (0 turns the limit off).
Generous, because participants behind one network (a lab, a campus) share an address."""
DEFAULT_WINDOW_MINUTES = 60.0
"""The limit's window, by default."""


@dataclass(frozen=True)
class SessionLimit:
    """At most ``sessions`` new sessions per address within ``window_minutes`` (0: none)."""

    sessions: int = 0
    window_minutes: float = DEFAULT_WINDOW_MINUTES

    def __post_init__(self) -> None:
        if isinstance(self.sessions, bool) or not isinstance(self.sessions, int) \
                or self.sessions < 0:
            raise ValueError(f"sessions per address {self.sessions!r} is not valid; expected "
                             "an int >= 0 (0: no limit)")
        if isinstance(self.window_minutes, bool) or not isinstance(
                self.window_minutes, int | float) or not self.window_minutes > 0:
            raise ValueError(f"window {self.window_minutes!r} is not valid; expected minutes "
                             "> 0")

    def refusal(self, connection: Connection, address_key: str | None) -> str | None:
        """Why a new session from ``address_key`` is refused now, or None if it is not."""
        if self.sessions == 0 or address_key is None:
            return None
        since = now_iso(-60.0 * self.window_minutes)
        started = connection.execute(_recent(), {"key": address_key, "since": since}).scalar()
        if started < self.sessions:
            return None
        return (f"too many new sessions from this address ({started} in the last "
                f"{self.window_minutes:g} minutes; at most {self.sessions}); try again later")


@functools.cache
def _recent() -> Select:
    """Sessions started from one address since a time (built once)."""
    return (select(func.count()).select_from(sessions)
            .where(sessions.c.address_key == bindparam("key"),
                   sessions.c.created_at >= bindparam("since")))
