"""The whole-number options of the commands of ``agents`` and ``replays`` (``quixote
train``, ``experiments``, ``replays``), checked when a command starts, before any training,
rendering or folder: a value below its least (``--jobs 0``, ``--seed -1``) is one line
naming the option and what it expects (a ``ValueError``, which ``quixote`` prints, exit 2).
Only the standard library, so ``quixote --help`` stays fast.
"""

from __future__ import annotations

__all__ = ["require_at_least"]


def require_at_least(*options: tuple[str, int | None, int]) -> None:
    """``ValueError`` for the first ``(option, value, least)`` whose given value (None: not
    given) is below its least.

    Examples
    --------
    >>> require_at_least(("--jobs", 4, 1), ("--episodes", None, 1))
    >>> require_at_least(("--seed", -1, 0))
    Traceback (most recent call last):
    ...
    ValueError: --seed -1 is not valid; expected a whole number at least 0
    """
    for option, value, least in options:
        if value is not None and value < least:
            raise ValueError(f"{option} {value} is not valid; expected a whole number at "
                             f"least {least}")
