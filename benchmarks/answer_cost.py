"""Where one answer's CPU goes: the study server's WSGI application called in one thread,
no HTTP server, each answer committed (``synchronous=FULL``) before the next.

    python benchmarks/answer_cost.py [--answers 3000]

Prints the CPU time (this process's user and system time) and the wall time per answer and
per bare hello-world request (``/healthz``) of the same application, the SQL statements an
answer sends to SQLite (counted by the driver's trace callback, ``BEGIN`` and ``COMMIT``
included), and then, from ``cProfile`` timing CPU time, the share of an answer's CPU in each
stage of the request. The profiler adds a cost per Python call, so small functions weigh
more there than they do unprofiled: read the shares as where to look, the first figures as
the cost. Sessions are written straight into a fresh SQLite database first
(``serve.py``'s :func:`prepare_sessions`).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import pstats
import sys
import tempfile
import time
from pathlib import Path

from machine_load import load_average
from serve import SECRET, TOKEN, make_replays, prepare_sessions
from sqlalchemy import event

STAGES = (
    ("the whole WSGI call", "__call__", "flask/app.py"),
    ("request context: URL matched, cookie session opened", "push", "ctx.py"),
    ("  of it: the session cookie opened (its signature checked, or remembered)",
     "open_session", ""),
    ("CSRF token compared", "require_csrf", "security.py"),
    ("JSON body read and parsed", "json_body", "context.py"),
    ("the answer step (through the group commit)", "run", "group_commit.py"),
    ("  of it: the step's own statements and checks", "<lambda>", "journey.py"),
    ("  of it: the commit", "do_commit", "default.py"),
    ("  of it: the connection taken from and given back to the pool", "connect", "engine/base.py"),
    ("  of it: followers woken (Event.set)", "set", "threading.py"),
    ("JSON response built", "jsonify", "__init__.py"),
    ("  of it: the next page's URL (url_for)", "url_for", "helpers.py"),
    ("response finished: headers, cookie", "process_response", "app.py"),
    ("request context popped", "pop", "ctx.py"),
)
"""(label, function name, end of its file's path) of each stage whose cumulative CPU is
printed (of several such functions, the outermost: the largest)."""


def answer_environ(client: dict, position: int) -> dict:
    """The WSGI environ of one answer (a fresh body stream each time)."""
    body = json.dumps({"answer": "both"}).encode()
    return {
        "REQUEST_METHOD": "POST", "SCRIPT_NAME": "",
        "PATH_INFO": f"/api/comparisons/{client['sid']}-{position}/answer",
        "QUERY_STRING": "", "SERVER_NAME": "127.0.0.1", "SERVER_PORT": "5000",
        "SERVER_PROTOCOL": "HTTP/1.1", "REMOTE_ADDR": "127.0.0.1",
        "HTTP_HOST": "127.0.0.1", "HTTP_COOKIE": client["cookie"],
        "HTTP_X_CSRF_TOKEN": client["csrf"], "CONTENT_TYPE": "application/json",
        "CONTENT_LENGTH": str(len(body)), "wsgi.input": io.BytesIO(body),
        "wsgi.url_scheme": "http", "wsgi.errors": sys.stderr, "wsgi.multithread": True,
        "wsgi.multiprocess": False, "wsgi.run_once": False, "wsgi.version": (1, 0),
    }


def hello_environ() -> dict:
    return {**answer_environ({"sid": "", "cookie": "", "csrf": ""}, 0),
            "REQUEST_METHOD": "GET", "PATH_INFO": "/healthz", "CONTENT_LENGTH": "0",
            "wsgi.input": io.BytesIO(b"")}


def call(app, environ: dict) -> None:
    """One request through the application; its status must be 200."""
    statuses = []
    body = app(environ, lambda status, headers, exc_info=None: statuses.append(status))
    b"".join(body)
    if hasattr(body, "close"):
        body.close()
    if not statuses[0].startswith("200"):
        raise RuntimeError(f"{environ['PATH_INFO']}: {statuses[0]}")


def timed(app, environs: list[dict]) -> tuple[float, float]:
    """CPU and wall seconds per request over ``environs``."""
    cpu, wall = time.process_time(), time.perf_counter()
    for environ in environs:
        call(app, environ)
    return ((time.process_time() - cpu) / len(environs),
            (time.perf_counter() - wall) / len(environs))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--answers", type=int, default=3000,
                        help="answers timed, and as many profiled (default 3000)")
    parser.add_argument("--top", type=int, default=0,
                        help="also print this many functions of most CPU of their own")
    args = parser.parse_args()
    if args.top < 0:
        parser.error(f"--top {args.top} is not valid; expected 0 or more")
    if args.answers < 3:
        parser.error(f"--answers {args.answers} is not valid; expected at least 3")
    load_before = load_average()
    sessions = -(-args.answers // 3)
    from study_server import create_app

    with tempfile.TemporaryDirectory(dir=Path.cwd()) as tmp:  # on the project's disk
        folder = Path(tmp)
        url = f"sqlite:///{folder / 'bench.sqlite3'}"
        replays = make_replays(folder)
        clients = prepare_sessions(folder, replays, url, 2 * sessions + 1)
        app = create_app({"INSTANCE_PATH": folder / "instance", "REPLAYS": str(replays),
                          "DATABASE_URL": url, "SECRET_KEY": SECRET,
                          "RESEARCHER_TOKEN": TOKEN})
        engine = app.extensions["quixote"].engine
        engine.dispose()
        statements: list[str] = []

        @event.listens_for(engine, "connect")
        def _trace(dbapi_connection, _record) -> None:
            dbapi_connection.set_trace_callback(statements.append)

        def answers(chosen: list[dict]) -> list[dict]:
            return [answer_environ(c, p) for c in chosen for p in (1, 2, 3)]

        call(app, hello_environ())
        for environ in answers(clients[:1]):  # warm: the statements compiled, the pool full
            call(app, environ)
        statements.clear()
        answer_cpu, answer_wall = timed(app, answers(clients[1:sessions + 1]))
        per_answer = len(statements) / (3 * sessions)
        kinds: dict[str, int] = {}
        for sql in statements:
            word = sql.split(None, 1)[0].upper()
            kinds[word] = kinds.get(word, 0) + 1
        hello_cpu, hello_wall = timed(app, [hello_environ() for _ in range(3 * sessions)])
        profiled = answers(clients[sessions + 1:])
        profile = cProfile.Profile(time.process_time)
        profile.enable()
        for environ in profiled:
            call(app, environ)
        profile.disable()
        engine.dispose()
    print(f"load average {load_average()} (before the run: {load_before})")
    print(f"one answer: {answer_cpu * 1e3:.3f} ms CPU, {answer_wall * 1e3:.3f} ms wall "
          f"({3 * sessions} answers, each committed before the next)")
    print(f"one hello-world request: {hello_cpu * 1e3:.3f} ms CPU, {hello_wall * 1e3:.3f} ms "
          f"wall; hello / answer CPU: {hello_cpu / answer_cpu:.2f}")
    print(f"SQL statements per answer: {per_answer:.2f} ("
          + ", ".join(f"{word} {count / (3 * sessions):.2f}"
                      for word, count in sorted(kinds.items())) + ")")
    stats = pstats.Stats(profile).stats
    total = next(ct for (file, _, name), (_, _, _, ct, _) in stats.items()
                 if name == "__call__" and file.endswith("flask/app.py"))
    print(f"profiled, CPU per answer {total / len(profiled) * 1e3:.3f} ms; share by stage:")
    for label, name, file_name in STAGES:
        spent = max((ct for (file, _, func), (_, _, _, ct, _) in stats.items()
                     if func == name and file.endswith(file_name)), default=0.0)
        print(f"  {100 * spent / total:5.1f}%  {label}")
    own = sorted(stats.items(), key=lambda item: -item[1][2])[:args.top]
    for (file, line, func), (_, calls, tottime, _, _) in own:
        print(f"  {100 * tottime / total:5.1f}% own  {calls / len(profiled):5.2f} calls  "
              f"{func} ({'/'.join(Path(file).parts[-2:])}:{line})")


if __name__ == "__main__":
    main()
