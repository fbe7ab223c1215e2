"""Where the study server listens and how many requests it serves at once, by default.

Apart from :mod:`study_server.serve` so that ``quixote``'s command line can show these
defaults without importing the server (waitress, Flask and the workbench take half a second
to import, on every ``quixote`` command).
"""

from __future__ import annotations

__all__ = ["DEFAULT_GRANIAN_THREADS", "DEFAULT_HOST", "DEFAULT_PORT", "DEFAULT_THREADS"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 5000
DEFAULT_THREADS = 32
"""Requests served at once. A thread whose write waits for the group commit costs little,
and more waiting writes make bigger batches: 32 threads stored about 30% more answers per
second than 8 in ``benchmarks/serve.py``."""
DEFAULT_GRANIAN_THREADS = 5
"""Threads calling the application under granian (``--server granian``), whose connections
are served in Rust: every thread running Python at once makes the group commit's writer wait
longer for the interpreter's lock (see :mod:`study_server.granian_serve`)."""
