"""Where the study server listens and how many requests it serves at once, by default.

Apart from :mod:`study_server.serving.waitress_serve` so that ``quixote``'s command line can show these
defaults without importing the server (waitress, Flask and the workbench take half a second
to import, on every ``quixote`` command).
"""

from __future__ import annotations

import sys
from importlib.util import find_spec

__all__ = ["DEFAULT_GRANIAN_THREADS", "DEFAULT_HOST", "DEFAULT_PORT", "DEFAULT_THREADS",
           "PROXY_HEADERS", "SERVERS", "chosen_server", "server_description"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 5000
DEFAULT_THREADS = 32
"""Requests served at once. A thread whose write waits for the group commit costs little,
and more waiting writes make bigger batches: 32 threads stored about 30% more answers per
second than 8 in ``benchmarks/serve.py``."""
DEFAULT_GRANIAN_THREADS = 10
"""Threads calling the application under granian (``--server granian``), whose connections
are served in Rust. Each thread holds one request, so the threads bound a group commit's
batch: while a commit waits for the disk, no more answers can join the next batch than
there are threads. With a disk whose fsync took 4 ms (a machine shared with other work), 10
threads stored more answers per second than 5 in each of three interleaved pairs of
``benchmarks/serve.py`` and halved the play step's p99 in each of two pairs of
``benchmarks/play.py`` (docs/measurements.md); every thread running Python at once also
makes the batch's writer wait longer for the interpreter's lock, which on a quiet machine
with a fast disk made 4 and 8 threads no better than 5 (see
:mod:`study_server.serving.granian_serve`)."""

PROXY_HEADERS = frozenset({"x-forwarded-proto", "x-forwarded-for"})
"""The headers of a trusted reverse proxy (``--trusted-proxy``) that either server believes:
the scheme (an HTTPS proxy makes the session cookie ``Secure``) and the participant's
address (for the per-address limit). Both servers apply them with waitress's own proxy
middleware; from any other peer they, and every other forwarding header, are removed."""

SERVERS = ("auto", "waitress", "granian")
"""What ``--server`` accepts; ``auto``, the default, is :func:`chosen_server`'s choice."""


def chosen_server(requested: str) -> str:
    """The server that ``--server requested`` serves with: ``waitress`` or ``granian``.

    ``auto`` is granian where it is installed (the ``granian`` extra) on Linux: under 100
    players stepping at once its acknowledgements' p99 was half of waitress's or less
    (``benchmarks/play.py``, docs/measurements.md). Elsewhere it is waitress, pure Python on every
    operating system: only on Linux does granian's worker end with its serving process when
    that one is killed outright."""
    if requested not in SERVERS:
        raise ValueError(f"server {requested!r} is not one of {', '.join(SERVERS)}")
    if requested != "auto":
        return requested
    if sys.platform != "linux" or find_spec("granian") is None:
        return "waitress"
    return "granian"


def server_description(requested: str) -> str:
    """:func:`chosen_server`'s choice in words, saying when ``auto`` made it: ``granian
    (--server auto)``."""
    return chosen_server(requested) + (" (--server auto)" if requested == "auto" else "")
