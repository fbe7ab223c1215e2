"""The server's keys: the secret key (which signs the session cookie and keys the
pseudonyms) and the researcher's token, and their comparison in constant time.

Each comes from an environment variable, else from a file in the instance folder, generated
once (atomically, so several servers of one study started together agree on it).
"""

from __future__ import annotations

import hmac
import os
import secrets
from pathlib import Path

__all__ = ["instance_secret", "tokens_match"]


def instance_secret(instance: Path, name: str, env: str) -> str:
    """``$env`` if set, else the contents of ``instance/name``, created once if missing."""
    value = os.environ.get(env, "").strip()
    if value:
        return value
    path = instance / name
    instance.mkdir(parents=True, exist_ok=True)
    try:
        descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        pass
    else:
        with os.fdopen(descriptor, "w") as handle:
            handle.write(secrets.token_urlsafe(32) + "\n")
            handle.flush()
            os.fsync(handle.fileno())
    for _attempt in range(50):  # another process may be writing it this instant
        value = path.read_text().strip()
        if value:
            return value
        os.sched_yield()
    raise ValueError(f"{path} is empty; expected a secret (delete the file to regenerate)")


def tokens_match(given: object, expected: str) -> bool:
    """Constant-time comparison of a presented token with the expected one."""
    return isinstance(given, str) and hmac.compare_digest(given.encode(), expected.encode())
