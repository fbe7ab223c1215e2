"""Serving the study with waitress, a production WSGI server (never Flask's debug server).

Why waitress rather than gunicorn: it is pure Python and runs the same on Linux, macOS and
Windows (a researcher's laptop as much as a server); it serves from threads in one process,
so the application, its database engine and its connection pool are built once and shared
(answers to SQLite are serialised by the database's write lock anyway, so worker processes
would add nothing but contention); it buffers request bodies and enforces a size limit
before the application sees them; and it needs no reverse proxy to be safe on a loopback
address.

Every refusal is the application's JSON error with the security headers: request bodies
are capped by the application (``MAX_BODY_BYTES``, a JSON 413) far below waitress's own
limit (:data:`SERVER_BODY_LIMIT`), and what waitress still refuses itself (a body over its
limit, a malformed request, headers too large) is answered in the same JSON form
(:class:`JsonErrorTask`). Behind an HTTPS reverse proxy, ``trusted_proxy`` names the
proxy's address: its ``X-Forwarded-Proto`` and ``X-Forwarded-For`` are then believed (the
cookie becomes ``Secure``, the per-address limit sees the participant's address); from
anyone else they are removed.
"""

from __future__ import annotations

import json
from collections.abc import Callable

import waitress
from flask import Flask
from waitress.channel import HTTPChannel
from waitress.task import ErrorTask

from study_server.routes.security import SECURITY_HEADERS
from study_server.serving.listen import DEFAULT_HOST, DEFAULT_PORT, DEFAULT_THREADS, PROXY_HEADERS
from study_server.serving.long_lived import freeze_long_lived
from study_server.workbench.routes import UPLOAD_BODY_BYTES

__all__ = ["CONNECTION_LIMIT", "DEFAULT_HOST", "DEFAULT_PORT", "DEFAULT_THREADS",
           "SERVER_BODY_LIMIT", "JsonErrorTask", "serve", "study_urls"]

CONNECTION_LIMIT = 500
"""Open connections at once (browsers keep several alive; waitress's default is 100)."""
SERVER_BODY_LIMIT = max(1024 * 1024, 2 * UPLOAD_BODY_BYTES)
"""waitress's own cap on a request body (it buffers at most this much per request); the
application refuses anything over ``MAX_BODY_BYTES`` (the workbench's uploads: over
``UPLOAD_BODY_BYTES``) long before, with its own JSON 413."""


class JsonErrorTask(ErrorTask):
    """waitress's own refusals in the application's form: a JSON ``{"error", "status"}``
    body with the security headers."""

    def execute(self) -> None:
        error = self.request.error
        body = json.dumps({"error": f"{error.reason.lower()}: {error.body}",
                           "status": error.code}).encode()
        self.status = f"{error.code} {error.reason}"
        self.response_headers.extend([("Content-Type", "application/json"),
                                      ("Cache-Control", "no-store"),
                                      *SECURITY_HEADERS.items()])
        self.set_close_on_finish()
        self.content_length = len(body)
        self.write(body)


class _JsonErrorChannel(HTTPChannel):
    error_task_class = JsonErrorTask


def study_urls(app: Flask, base: str) -> dict[str, str]:
    """The participant's and the researcher's URLs under ``base`` (``http://host:port``);
    the researcher's without the token (which a log must not carry)."""
    return {"participant": f"{base}/", "researcher": f"{base}/researcher/login",
            "token": app.config.get("RESEARCHER_TOKEN_SOURCE", "the server's configuration")}


def serve(app: Flask, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
          threads: int = DEFAULT_THREADS,
          announce: Callable[[dict[str, str]], None] | None = None,
          trusted_proxy: str | None = None) -> None:
    """Serve ``app`` until interrupted; ``announce`` receives the URLs once listening.

    ``port=0`` picks a free port (the announced URLs carry the real one). ``trusted_proxy``:
    the address of a reverse proxy whose ``X-Forwarded-Proto``/``-For`` are believed.
    """
    if not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"port {port!r} is not valid; expected 0-65535")
    proxy = ({"trusted_proxy": trusted_proxy, "trusted_proxy_headers": set(PROXY_HEADERS)}
             if trusted_proxy else {})
    server = waitress.create_server(app, host=host, port=port, threads=threads,
                                    max_request_body_size=SERVER_BODY_LIMIT,
                                    ident="study-server", clear_untrusted_proxy_headers=True,
                                    connection_limit=CONNECTION_LIMIT, channel_timeout=60,
                                    **proxy)
    server.channel_class = _JsonErrorChannel
    freeze_long_lived()  # the application's modules and tables, out of the collector's walk
    if announce is not None:
        announce(study_urls(app, f"http://{host}:{server.effective_port}"))
    server.run()
