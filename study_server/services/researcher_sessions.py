"""The researcher's logins, kept on the server, so that logging out ends one.

A login opens a session: a random id (256 bits) goes into the browser's signed cookie, and
the table ``researcher_sessions`` keeps only the id's sha256, when the session expires, and
a fingerprint of the token it was opened with (a keyed hash: the token cannot be read back
from it). A request belongs to the researcher only while its id has a row that has not
expired by the server's clock and carries the fingerprint of the server's token now. So:

- logging out deletes the row, and a cookie copied before is refused after;
- the lifetime (``RESEARCHER_SESSION_LIFETIME``) is checked here, not trusted to the cookie;
- a changed token (the server started again with another) revokes every session at once;
- reading the table gives no way in: it holds no session id and no token.

Scripts that send the token itself (``Authorization: Bearer``) open no session:
:mod:`study_server.routes.context`.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets
from dataclasses import dataclass
from datetime import timedelta

from sqlalchemy import Engine, or_, select

from study_server.storage.db import now_iso, read_transaction, write_transaction
from study_server.storage.tables import researcher_sessions

__all__ = ["ResearcherSessions"]


def _digest(session_id: str) -> str:
    """What the table keeps of a session id."""
    return hashlib.sha256(session_id.encode()).hexdigest()


@dataclass(frozen=True)
class ResearcherSessions:
    """The researcher's sessions in one study database."""

    engine: Engine
    key: bytes
    """Key of the token's fingerprint (the server's secret key)."""
    lifetime: timedelta
    """How long a login lasts."""

    def __post_init__(self) -> None:
        if not isinstance(self.lifetime, timedelta) or self.lifetime <= timedelta(0):
            raise ValueError(f"RESEARCHER_SESSION_LIFETIME {self.lifetime!r} is not valid; "
                             "expected a datetime.timedelta longer than zero")

    def fingerprint(self, token: str) -> str:
        """The keyed hash of ``token`` that a session opened with it carries."""
        return hmac.new(self.key, b"researcher-token:" + token.encode(),
                        hashlib.sha256).hexdigest()

    def open(self, token: str) -> str:
        """A new session for the (already checked) ``token``; its id, for the cookie.
        Expired sessions, and those of another token, are deleted on the way."""
        session_id = secrets.token_urlsafe(32)
        fingerprint, now = self.fingerprint(token), now_iso()
        table = researcher_sessions
        with write_transaction(self.engine) as connection:
            connection.execute(table.delete().where(or_(
                table.c.expires_at <= now, table.c.token_fingerprint != fingerprint)))
            connection.execute(table.insert().values(
                id_sha256=_digest(session_id), token_fingerprint=fingerprint,
                created_at=now, expires_at=now_iso(self.lifetime.total_seconds())))
        return session_id

    def is_open(self, session_id: object, token: str) -> bool:
        """Whether ``session_id`` (from a cookie: anything) names a session that has not
        expired, opened with ``token``."""
        if not isinstance(session_id, str) or not session_id:
            return False
        table = researcher_sessions
        with read_transaction(self.engine) as connection:
            row = connection.execute(
                select(table.c.token_fingerprint, table.c.expires_at)
                .where(table.c.id_sha256 == _digest(session_id))).first()
        return (row is not None and row.expires_at > now_iso()
                and hmac.compare_digest(row.token_fingerprint, self.fingerprint(token)))

    def close(self, session_id: object) -> None:
        """End the session ``session_id`` (nothing when there is none)."""
        if isinstance(session_id, str) and session_id:
            with write_transaction(self.engine) as connection:
                connection.execute(researcher_sessions.delete().where(
                    researcher_sessions.c.id_sha256 == _digest(session_id)))
