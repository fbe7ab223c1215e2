"""Serving the study with waitress, a production WSGI server (never Flask's debug server).

Why waitress rather than gunicorn: it is pure Python and runs the same on Linux, macOS and
Windows (a researcher's laptop as much as a server); it serves from threads in one process,
so the application, its database engine and its connection pool are built once and shared
(answers to SQLite are serialised by the database's write lock anyway, so worker processes
would add nothing but contention); it buffers request bodies and enforces a size limit
before the application sees them; and it needs no reverse proxy to be safe on a loopback
address.
"""

from __future__ import annotations

from collections.abc import Callable

import waitress
from flask import Flask

from study_server.app import MAX_BODY_BYTES
from study_server.workbench.views import UPLOAD_BODY_BYTES

__all__ = ["CONNECTION_LIMIT", "DEFAULT_HOST", "DEFAULT_PORT", "DEFAULT_THREADS", "serve",
           "study_urls"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 5000
DEFAULT_THREADS = 32
"""Requests served at once. A thread whose write waits for the group commit costs little,
and more waiting writes make bigger batches: 32 threads stored about 30% more answers per
second than 8 in ``benchmarks/serve.py``."""
CONNECTION_LIMIT = 500
"""Open connections at once (browsers keep several alive; waitress's default is 100)."""


def study_urls(app: Flask, base: str) -> dict[str, str]:
    """The participant's and the researcher's URLs under ``base`` (``http://host:port``)."""
    token = app.config["RESEARCHER_TOKEN"]
    return {"participant": f"{base}/", "researcher": f"{base}/researcher/login?token={token}"}


def serve(app: Flask, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
          threads: int = DEFAULT_THREADS,
          announce: Callable[[dict[str, str]], None] | None = None) -> None:
    """Serve ``app`` until interrupted; ``announce`` receives the URLs once listening.

    ``port=0`` picks a free port (the announced URLs carry the real one).
    """
    if not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"port {port!r} is not valid; expected 0-65535")
    server = waitress.create_server(app, host=host, port=port, threads=threads,
                                    max_request_body_size=max(4 * MAX_BODY_BYTES,
                                                              4 * UPLOAD_BODY_BYTES),
                                    ident="study-server", clear_untrusted_proxy_headers=True,
                                    connection_limit=CONNECTION_LIMIT, channel_timeout=60)
    if announce is not None:
        announce(study_urls(app, f"http://{host}:{server.effective_port}"))
    server.run()
