"""Playback as the server measures it: when a replay's end may be reported, and what watch
time a client may claim.

A comparison is *shown* when the participant's page fetches it (the server writes the time).
A replay *could start* when it was shown; in the ``sequential`` layout the second replay
could start only when the first one's end was reported. The player shows each of a
replay's steps for ``1 / playback_speed`` seconds, so a replay of ``n`` steps lasts
``n / playback_speed`` seconds (:func:`replay_seconds`). An end report is accepted only when
the server's clock says at least that long, less :data:`TOLERANCE_SECONDS`, has passed since
the replay could start, and the watch time the client claims must lie within what was
possible: from the replay's length (less the tolerance) to the time since it could start
(plus the tolerance).

Why a tolerance, and why half a second: the server's interval (from writing ``shown_at``,
before the page receives the replays, to receiving the end report) contains the client's
(from pressing play to the player's last step), and browser timers only ever fire late, so
an honest client never needs it; it covers the two clocks' different rates and the
granularity of timers. Half a second lets a dishonest client skip at most that much of a
replay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from study_server.storage.db import elapsed_seconds

__all__ = [
    "TOLERANCE_SECONDS",
    "EndReport",
    "PlaybackError",
    "check_end",
    "elapsed_seconds",
    "replay_seconds",
    "watch_seconds_value",
]

TOLERANCE_SECONDS = 0.5
"""How much sooner than its length a replay's end may be reported (see the module text)."""


class PlaybackError(ValueError):
    """An end report the server refuses; ``status`` is the HTTP status to answer with."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass(frozen=True)
class EndReport:
    """An accepted end report: the client's claimed and the server's measured seconds."""

    watch_seconds: float
    server_seconds: float


def replay_seconds(view: dict[str, Any], speed: float) -> float:
    """How long a participant view of a replay plays at ``speed`` steps per second."""
    if not isinstance(speed, int | float) or isinstance(speed, bool) or not speed > 0:
        raise ValueError(f"speed {speed!r} is not valid; expected steps per second > 0")
    return len(view["steps"]) / float(speed)


def watch_seconds_value(value: Any) -> float:
    """A client's ``watch_seconds`` as a finite float, or a 400 :class:`PlaybackError`."""
    expected = "expected a number of seconds"
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise PlaybackError(400, f"watch_seconds {value!r} is not valid; {expected}")
    try:
        seconds = float(value)
    except OverflowError:  # an int too large for a float
        raise PlaybackError(400, f"watch_seconds {str(value)[:20]}... is not valid; "
                                 f"{expected}") from None
    if not math.isfinite(seconds) or seconds < 0:
        raise PlaybackError(400, f"watch_seconds {value!r} is not valid; {expected} >= 0")
    return seconds


def check_end(replay: int, length: float, could_start_at: str | None, now: str,
              watch_seconds: float, speed: float) -> EndReport:
    """Accept or refuse the report that ``replay`` (1 or 2) played to its end at ``now``.

    ``could_start_at`` is when the replay could start (None: not yet, which is refused).
    """
    if could_start_at is None:
        raise PlaybackError(409, f"replay {replay} cannot have ended: it has not been shown "
                                 "yet (the page shows it after fetching the comparison"
                                 + (" and after the first replay has ended)" if replay == 2
                                    else ")"))
    elapsed = elapsed_seconds(could_start_at, now)
    if elapsed < length - TOLERANCE_SECONDS:
        raise PlaybackError(409, f"replay {replay} cannot have ended yet: it plays for "
                                 f"{length:.1f} s at {speed:g} steps per second and could "
                                 f"start {elapsed:.1f} s ago; watch it to the end first")
    low, high = max(0.0, length - TOLERANCE_SECONDS), elapsed + TOLERANCE_SECONDS
    if not low <= watch_seconds <= high:
        raise PlaybackError(400, f"watch_seconds {watch_seconds:g} is not possible for replay "
                                 f"{replay}: it plays for {length:.1f} s and could start "
                                 f"{elapsed:.1f} s ago; expected from {low:.1f} to "
                                 f"{high:.1f}")
    return EndReport(watch_seconds=watch_seconds, server_seconds=elapsed)
