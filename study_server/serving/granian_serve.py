"""Serving the study with granian (the ``granian`` extra): HTTP in Rust, the application in
one worker process, called from a few threads.

waitress (:mod:`study_server.serving.waitress_serve`) reads and parses every request in Python, in one thread
that takes turns with the request threads under the interpreter's lock. With granian the
connections, the parsing and the sending happen in Rust, outside that lock, and the
application runs in ``threads`` threads of one worker process, so the study's group commit,
its database pool and its caches are built once, as under waitress. Under
``benchmarks/play.py`` (100 players stepping at once) the acknowledgement's p99 was about
half or less of waitress's in interleaved runs (see docs/measurements.md). A request waiting
for the group commit costs a thread little and a thread's request can join the next batch,
but every thread that runs Python at once makes the batch's writer wait longer for the lock:
:data:`~study_server.serving.listen.DEFAULT_GRANIAN_THREADS` says how the default was
chosen.

What differs from ``quixote serve`` with waitress: granian's own refusals (a malformed
request) are its plain responses, not the application's JSON; request bodies are capped by
the application alone (``MAX_BODY_BYTES``, a JSON 413, checked against the declared length
before the body is read); and the server is two processes, the serving one and its worker,
which ends with it (on Linux; elsewhere stop the serving process with Ctrl-C or SIGTERM,
never ``kill -9``). A trusted proxy's headers are treated as waitress treats them, by
waitress's own middleware (:func:`believe_proxy`).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable
from functools import partial

from flask import Flask
from waitress.proxy_headers import proxy_headers_middleware

from study_server.app import create_app
from study_server.serving.listen import DEFAULT_GRANIAN_THREADS, PROXY_HEADERS
from study_server.serving.long_lived import freeze_long_lived
from study_server.serving.waitress_serve import study_urls

__all__ = ["believe_proxy", "serve_granian"]

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _worker_application(config: dict, host: str, port: int,
                        announce: Callable[[dict[str, str]], None] | None,
                        trusted_proxy: str | None = None) -> Flask:
    """The application, built in granian's worker process (its callback loader); the URLs
    are announced from there once the worker accepts connections. Nothing of this runs in
    the serving process, which forks the worker: a thread of its own alive at the fork could
    leave the worker a lock that no thread will ever release."""
    _end_with_parent()
    app = create_app(dict(config))  # create_app takes INSTANCE_PATH out of what it is given
    believe_proxy(app, trusted_proxy)
    freeze_long_lived()  # as quixote serve does
    if announce is not None:
        urls = study_urls(app, f"http://{host}:{port}")
        threading.Thread(target=_announce_when_listening, args=(host, port, urls, announce),
                         name="announce", daemon=True).start()
    return app


def believe_proxy(app: Flask, trusted_proxy: str | None) -> None:
    """Treat ``app``'s forwarding headers as waitress does, by waitress's own middleware:
    :data:`~study_server.serving.listen.PROXY_HEADERS` believed from ``trusted_proxy``, every
    forwarding header removed from anyone else (from everyone when it is None)."""
    app.wsgi_app = proxy_headers_middleware(
        app.wsgi_app, trusted_proxy=trusted_proxy, trusted_proxy_headers=set(PROXY_HEADERS),
        clear_untrusted=True)


def _end_with_parent() -> None:
    """On Linux, ask the kernel to send this worker SIGTERM when the serving process ends:
    killed outright (``kill -9``), it cannot stop its worker, which would otherwise go on
    serving the study alone on the shared socket."""
    if sys.platform != "linux":
        return
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    parent = multiprocessing.parent_process()
    if parent is not None and os.getppid() != parent.pid:  # it ended before the request
        os.kill(os.getpid(), signal.SIGTERM)


def _free_port(host: str) -> int:
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]


def serve_granian(config: dict, host: str, port: int, threads: int = DEFAULT_GRANIAN_THREADS,
                  announce: Callable[[dict[str, str]], None] | None = None,
                  trusted_proxy: str | None = None) -> None:
    """Serve the application of ``config`` (:func:`~study_server.app.create_app`'s) with
    granian until interrupted; ``announce`` receives the URLs once it listens. ``port=0``
    picks a free port. ``trusted_proxy``: the address of a reverse proxy whose
    ``X-Forwarded-Proto``/``-For`` are believed (:data:`~study_server.serving.listen.PROXY_HEADERS`),
    as under waitress. The application is built here first, so that a bad configuration
    fails with its own error before any worker starts, and the instance folder's keys and
    schema exist once the worker builds its own."""
    try:  # the granian extra, optional: imported only to serve with it
        from granian.constants import Interfaces
        from granian.server import Server
    except ImportError:
        raise ValueError("--server granian needs the granian extra: pip install "
                         "'quixote-study[granian]' (or serve with --server waitress)") from None
    if not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"port {port!r} is not valid; expected 0-65535")
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads {threads!r} is not valid; expected an int >= 1")
    checked = create_app({**config, "WORKBENCH_WARM_UP": False})
    checked.extensions["quixote"].engine.dispose()
    port = port or _free_port(host)
    server = Server("study", address=host, port=port, interface=Interfaces.WSGI, workers=1,
                    blocking_threads=threads, websockets=False, log_access=False)
    server.serve(target_loader=partial(_worker_application, config, host, port, announce,
                                       trusted_proxy), wrap_loader=False)


def _announce_when_listening(host: str, port: int, urls: dict[str, str],
                             announce: Callable[[dict[str, str]], None],
                             seconds: float = 120.0) -> None:
    """Call ``announce(urls)`` once a connection to ``host:port`` is accepted."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            with socket.create_connection((host, port), timeout=1):
                announce(urls)
                return
        except OSError:
            time.sleep(0.05)
