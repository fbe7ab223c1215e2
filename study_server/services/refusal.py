"""The refusal of a participant's request (re-exported by :mod:`study_server.services.journey`)."""

from __future__ import annotations

__all__ = ["Refused"]


class Refused(Exception):
    """A participant's request that is not allowed: nothing was changed. ``retry_after``
    (seconds) says when the same request may succeed, for a request that came too soon."""

    def __init__(self, status: int, message: str, retry_after: float | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.retry_after = retry_after
