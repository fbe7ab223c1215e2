"""Speed of the study server: the answer endpoint at 32 concurrent clients on loopback, with
full durability (SQLite WAL, synchronous=FULL, every answer committed before it is
acknowledged, several answers sharing one commit under load: group commit), and the
same server's bare ``/healthz`` endpoint in the same run.

    python benchmarks/serve.py [--clients 32] [--answers-per-client 150] [--threads 32]
                               [--server auto|waitress|granian] [--workers N]
                               [--db postgresql+psycopg://...]

Sessions ready to answer (consented, pairs assigned, both replays reported ended) are
written straight into the database first; the timed part is only HTTP requests to a real
``quixote serve`` process, each answer acknowledged after its commit. Clients are separate
processes, each with one keep-alive connection, sending one request after another; they
send pre-encoded bytes and read each response with a few lines of parsing, so that on a
small machine the clients' CPU goes to the server rather than to ``http.client``. Last, the
cost of one answer without HTTP: the comparisons phase's ``answer`` step called in one
thread. ``--server waitress --threads 8`` against waitress's default 32 shows what the
thread count does to the group commit.

Beside each rate, the CPU time the server (its serving process and workers, every thread)
used per answer and per hello-world request, which a machine loaded by other work spoils far
less than it spoils the rates; and this disk's ``fsync`` latency, the floor under every
commit.

Last of the HTTP part, a kill round: the clients answer fresh sessions as fast as they can,
and a second into it the server and its workers are killed together (SIGKILL to the process
group, as a power cut or the OOM killer would); every answer acknowledged before the kill
must then be in the database.

``--workers N`` serves the same study with gunicorn instead: N worker processes (gthread,
``--threads`` each) built by ``study_server.serving.wsgi``, sharing the SQLite file through its
locking, or the PostgreSQL database given with ``--db`` (emptied first).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import re
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine_load import load_average

from study_server.serving.listen import DEFAULT_THREADS, SERVERS, server_description

SECRET = "benchmark-secret-key"
TOKEN = "benchmark-researcher-token"
IN_PROCESS_SESSIONS = 300
KILL_SESSIONS_PER_CLIENT = 200
"""Sessions each client may answer in the kill round (far more than it gets through)."""
KILL_AFTER_SECONDS = 1.0


def make_replays(folder: Path) -> Path:
    """The nine replays, from short training runs (their quality does not matter here)."""
    out = folder / "replays"
    subprocess.run([sys.executable, "-m", "quixote", "replays", "--out", str(out), "--media",
                    "none", "--episodes", "20000", "--cache", str(folder / "policies")],
                   check=True, capture_output=True)
    return out


def prepare_sessions(folder: Path, replays: Path, url: str, count: int) -> list[dict]:
    """``count`` sessions at their first comparison with both replays ended; their cookies."""
    from study_server import create_app
    from study_server.phases.comparisons.storage import comparisons
    from study_server.storage.db import now_iso, write_transaction
    from study_server.storage.tables import sessions

    app = create_app({"INSTANCE_PATH": folder / "instance", "REPLAYS": str(replays),
                      "DATABASE_URL": url, "SECRET_KEY": SECRET,
                      "RESEARCHER_TOKEN": TOKEN})
    journey = app.extensions["quixote"]
    signer = app.session_interface.get_signing_serializer(app)
    now = now_iso()
    clients = []
    with write_transaction(journey.engine) as connection:
        for n in range(count):
            sid, csrf = f"bench{n:06d}", f"csrf{n:06d}"
            connection.execute(sessions.insert().values(
                id=sid, participant=sid, preview=False, state="comparing", created_at=now,
                updated_at=now, consent_version="1", design_sha256=journey.design.sha256))
            for position, condition in enumerate(("C1", "C2", "C3"), start=1):
                connection.execute(comparisons.insert().values(
                    token=f"{sid}-{position}", session_id=sid, position=position,
                    condition=condition, other_agent="human", quixote_position=1,
                    first_sha256="0" * 64, second_sha256="0" * 64, shown_at=now,
                    first_ended_at=now, second_ended_at=now, first_watch_seconds=1.0,
                    second_watch_seconds=1.0))
            clients.append({"cookie": "study_session=" + signer.dumps(
                {"sid": sid, "csrf_token": csrf}), "csrf": csrf, "sid": sid})
    journey.engine.dispose()
    return clients


def start_server(folder: Path, replays: Path, url: str, threads: int | None,
                 extra: tuple[str, ...] = ()):
    """``quixote serve`` on a free loopback port (``threads`` None: the server's default;
    ``extra``: more arguments, e.g. a ``--config`` or ``--server granian``); its output goes
    to a log file."""
    env = {**os.environ, "QUIXOTE_SECRET_KEY": SECRET, "QUIXOTE_RESEARCHER_TOKEN": TOKEN}
    log = folder / "server.log"
    with log.open("w") as output:
        process = subprocess.Popen(
            [sys.executable, "-m", "quixote", "serve", "--port", "0", "--instance",
             str(folder / "instance"), "--replays", str(replays), "--db", url,
             *(["--threads", str(threads)] if threads else []), *extra],
            stdout=output, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and process.poll() is None:
        found = re.search(r"participant URL: http://127\.0\.0\.1:(\d+)/", log.read_text())
        if found:
            return process, int(found.group(1))
        time.sleep(0.05)
    process.kill()
    raise RuntimeError("the server did not start: " + log.read_text())


def add_server_argument(parser: argparse.ArgumentParser) -> None:
    """``--server``, passed on to ``quixote serve`` (``auto`` by default, as there)."""
    parser.add_argument("--server", choices=SERVERS, default="auto",
                        help="quixote serve --server (default auto: granian if the granian "
                             "extra is installed, else waitress)")


def server_label(server: str, workers: int, threads: int | None) -> str:
    """What served a run, as the benchmarks print it (``server`` as ``--server`` names it;
    ``threads`` None: the server's default)."""
    if workers:
        return f"gunicorn, {workers} workers x {threads or DEFAULT_THREADS} threads"
    return f"{server_description(server)}, {threads or 'its default number of'} threads"


def start_workers(folder: Path, replays: Path, url: str, workers: int, threads: int):
    """gunicorn with ``workers`` processes of ``threads`` threads on a free loopback port."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    env = {**os.environ, "QUIXOTE_SECRET_KEY": SECRET, "QUIXOTE_RESEARCHER_TOKEN": TOKEN,
           "QUIXOTE_INSTANCE": str(folder / "instance"), "QUIXOTE_REPLAYS": str(replays),
           "QUIXOTE_DATABASE_URL": url}
    log = folder / "server.log"
    with log.open("w") as output:
        process = subprocess.Popen(
            [sys.executable, "-m", "gunicorn", "--bind", f"127.0.0.1:{port}", "--workers",
             str(workers), "--worker-class", "gthread", "--threads", str(threads),
             "--backlog", "512", "study_server.serving.wsgi:app_from_environment()"],
            stdout=output, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and process.poll() is None:
        if log.read_text().count("Booting worker") >= workers:
            try:
                with socket.create_connection(("127.0.0.1", port), timeout=1) as probe:
                    probe.sendall(encode_request("GET", "/healthz", None, {}))
                    if read_response(probe, b"")[0] == 200:
                        time.sleep(2)  # every worker has imported the application
                        return process, port
            except OSError:
                pass
        time.sleep(0.1)
    process.kill()
    raise RuntimeError("gunicorn did not start: " + log.read_text())


def encode_request(method: str, path: str, body: str | None, headers: dict) -> bytes:
    """One HTTP/1.1 request as the bytes a keep-alive client sends."""
    data = body.encode() if body is not None else b""
    lines = [f"{method} {path} HTTP/1.1", "Host: 127.0.0.1",
             *(f"{name}: {value}" for name, value in headers.items())]
    if body is not None:
        lines.append(f"Content-Length: {len(data)}")
    return ("\r\n".join(lines) + "\r\n\r\n").encode() + data


def read_response(sock: socket.socket, buffer: bytes) -> tuple[int, bytes]:
    """Read one response (the server always sends Content-Length); its status and whatever
    arrived after it."""
    while b"\r\n\r\n" not in buffer:
        chunk = sock.recv(65536)
        if not chunk:
            raise RuntimeError("the server closed the connection")
        buffer += chunk
    head, _, rest = buffer.partition(b"\r\n\r\n")
    length = re.search(rb"(?im)^content-length: *(\d+)", head)
    if length is None:
        raise RuntimeError(f"a response without Content-Length: {head[:200]!r}")
    while len(rest) < int(length.group(1)):
        chunk = sock.recv(65536)
        if not chunk:
            raise RuntimeError("the server closed the connection mid-response")
        rest += chunk
    return int(head.split(b" ", 2)[1]), rest[int(length.group(1)):]


def _client(job) -> list[float]:
    """One client: its requests one after another; the latency of each, in seconds."""
    port, requests, start_at = job
    encoded = [encode_request(*request) for request in requests]
    sock = socket.create_connection(("127.0.0.1", port), timeout=60)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    while time.time() < start_at:
        time.sleep(0.001)
    latencies, buffer = [], b""
    first_sent = time.time()
    for raw, (method, path, _, _) in zip(encoded, requests, strict=True):
        began = time.perf_counter()
        sock.sendall(raw)
        status, buffer = read_response(sock, buffer)
        latencies.append(time.perf_counter() - began)
        if status != 200:
            raise RuntimeError(f"{method} {path}: HTTP {status}")
    last_received = time.time()
    sock.close()
    return latencies, first_sent, last_received


def _kill_client(job) -> list[str]:
    """One client of the kill round: answers one after another until the server is gone;
    the comparison tokens of the answers acknowledged (HTTP 200)."""
    port, requests, start_at = job
    sock = socket.create_connection(("127.0.0.1", port), timeout=60)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    while time.time() < start_at:
        time.sleep(0.001)
    acknowledged, buffer = [], b""
    try:
        for request in requests:
            sock.sendall(encode_request(*request))
            status, buffer = read_response(sock, buffer)
            if status == 200:
                acknowledged.append(request[1].split("/")[3])
    except (OSError, RuntimeError):  # the server was killed
        pass
    finally:
        sock.close()
    return acknowledged


def kill_round(pool, port: int, process: subprocess.Popen, url: str,
               per_client: list[list]) -> tuple[int, int]:
    """Answers from every client; :data:`KILL_AFTER_SECONDS` in, SIGKILL to the server's
    process group. Returns (answers acknowledged, of them not in the database)."""
    start_at = time.time() + 0.5
    running = pool.map_async(_kill_client, [(port, r, start_at) for r in per_client])
    time.sleep(max(0.0, start_at + KILL_AFTER_SECONDS - time.time()))
    os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)
    acknowledged = {token for tokens in running.get(timeout=120) for token in tokens}
    import sqlalchemy as sa

    engine = sa.create_engine(url)
    with engine.connect() as connection:
        stored = {row[0] for row in connection.execute(
            sa.text("SELECT comparison_token FROM answers"))}
    engine.dispose()
    return len(acknowledged), len(acknowledged - stored)


def server_cpu_seconds(pid: int) -> float:
    """CPU seconds (user and system) of process ``pid`` and its children (granian's or
    gunicorn's workers) so far (Linux)."""
    def own(process: int) -> float:
        fields = Path(f"/proc/{process}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    return own(pid) + sum(own(int(child)) for child in children)


def fsync_latency(folder: Path, count: int = 200) -> list[float]:
    """Seconds of ``fsync`` after a 4 KiB write, ``count`` times: the disk's own floor under
    every durable acknowledgement."""
    path = folder / "fsync.probe"
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT, 0o600)
    times = []
    try:
        for _ in range(count):
            os.write(descriptor, b"x" * 4096)
            began = time.perf_counter()
            os.fsync(descriptor)
            times.append(time.perf_counter() - began)
    finally:
        os.close(descriptor)
        path.unlink()
    return sorted(times)


def run_phase(pool, port: int, per_client: list[list],
              server: int) -> tuple[float, list[float], float]:
    """All clients at once; return the wall time from the first request sent to the last
    response received (by the clock every process shares), every latency, and the CPU
    seconds the server process ``server`` and its workers used meanwhile (from just before the first request
    to just after the last response)."""
    start_at = time.time() + 0.5
    running = pool.map_async(_client, [(port, requests, start_at) for requests in per_client])
    time.sleep(max(0.0, start_at - 0.1 - time.time()))
    cpu_before = server_cpu_seconds(server)
    results = running.get()
    cpu = server_cpu_seconds(server) - cpu_before
    elapsed = max(r[2] for r in results) - min(r[1] for r in results)
    return elapsed, sorted(x for result in results for x in result[0]), cpu


def answer_in_process(folder: Path, replays: Path, url: str,
                      clients: list[dict]) -> float:
    """Seconds per answer of the comparisons phase's ``answer`` step alone: one thread, no
    HTTP, each answer committed (through the group commit) before the next."""
    from study_server import create_app
    from study_server.phases.comparisons.steps import answer

    app = create_app({"INSTANCE_PATH": folder / "instance", "REPLAYS": str(replays),
                      "DATABASE_URL": url, "SECRET_KEY": SECRET,
                      "RESEARCHER_TOKEN": TOKEN})
    journey = app.extensions["quixote"]
    began = time.perf_counter()
    for client in clients:
        for position in (1, 2, 3):
            answer(journey, client["sid"], f"{client['sid']}-{position}", "both")
    elapsed = time.perf_counter() - began
    journey.engine.dispose()
    return elapsed / (3 * len(clients))


def empty_postgres(url: str) -> None:
    """Drop the study's tables from a PostgreSQL database, for a fresh start."""
    import sqlalchemy as sa

    engine = sa.create_engine(url)
    with engine.begin() as connection:
        connection.execute(sa.text("DROP VIEW IF EXISTS answers_export"))
        for table in ("answers", "comparisons", "sessions", "assignment_lock",
                      "schema_version"):
            connection.execute(sa.text(f"DROP TABLE IF EXISTS {table} CASCADE"))
    engine.dispose()


def count_answers(url: str) -> int:
    """Answers stored in the study database."""
    import sqlalchemy as sa

    engine = sa.create_engine(url)
    with engine.connect() as connection:
        stored = connection.execute(sa.text("SELECT count(*) FROM answers")).scalar()
    engine.dispose()
    return stored


def percentile(sorted_values: list[float], q: float) -> float:
    return sorted_values[min(len(sorted_values) - 1, int(q * len(sorted_values)))]


def answer_requests(clients: list[dict]) -> list:
    """Three answers per session, in order."""
    requests = []
    for client in clients:
        headers = {"Cookie": client["cookie"], "X-CSRF-Token": client["csrf"],
                   "Content-Type": "application/json"}
        for position in (1, 2, 3):
            requests.append(("POST", f"/api/comparisons/{client['sid']}-{position}/answer",
                             json.dumps({"answer": "both"}), headers))
    return requests


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=32)
    parser.add_argument("--answers-per-client", type=int, default=150)
    parser.add_argument("--threads", type=int, default=None,
                        help="server threads (per worker with --workers; default: the "
                             "server's)")
    add_server_argument(parser)
    parser.add_argument("--workers", type=int, default=0,
                        help="gunicorn worker processes instead of one quixote serve")
    parser.add_argument("--db", metavar="URL", help="a PostgreSQL database to use (emptied "
                        "first) instead of a fresh SQLite file")
    args = parser.parse_args()
    load_before = load_average()
    sessions_per_client = -(-args.answers_per_client // 3)
    with tempfile.TemporaryDirectory(dir=Path.cwd()) as tmp:  # on the project's disk
        folder = Path(tmp)
        database = folder / "bench.sqlite3"
        url = args.db or f"sqlite:///{database}"
        if args.db:
            empty_postgres(args.db)
        disk = fsync_latency(folder)
        replays = make_replays(folder)
        kill_sessions = args.clients * KILL_SESSIONS_PER_CLIENT
        clients = prepare_sessions(folder, replays, url, args.clients * sessions_per_client
                                   + IN_PROCESS_SESSIONS + kill_sessions)
        clients, alone, doomed = (clients[:args.clients * sessions_per_client],
                                  clients[-IN_PROCESS_SESSIONS - kill_sessions:-kill_sessions],
                                  clients[-kill_sessions:])
        if args.workers:
            process, port = start_workers(folder, replays, url, args.workers,
                                          args.threads or DEFAULT_THREADS)
        else:
            process, port = start_server(folder, replays, url, args.threads,
                                         ("--server", args.server))
        try:
            with multiprocessing.get_context("spawn").Pool(args.clients) as pool:
                per_client = [answer_requests(clients[i::args.clients])
                              for i in range(args.clients)]
                answer_time, answer_lat, answer_cpu = run_phase(pool, port, per_client,
                                                                process.pid)
                hello = [[("GET", "/healthz", None, {})] * len(r) for r in per_client]
                hello_time, hello_lat, hello_cpu = run_phase(pool, port, hello, process.pid)
                stored = count_answers(url)
                killed = kill_round(pool, port, process, url,
                                    [answer_requests(doomed[i::args.clients])
                                     for i in range(args.clients)])
        finally:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGTERM)
                process.wait(timeout=30)
        one_answer = answer_in_process(folder, replays, url, alone)
        if args.db:
            storage = "PostgreSQL"
        else:
            with sqlite3.connect(database) as connection:
                mode = connection.execute("PRAGMA journal_mode").fetchone()[0]
            storage = f"SQLite {mode}, synchronous=FULL"
    answers_rate = len(answer_lat) / answer_time
    hello_rate = len(hello_lat) / hello_time
    server = server_label(args.server, args.workers, args.threads)
    print(f"load average {load_average()} (before the run: {load_before})")
    print(f"server: {server}; {storage}; {args.clients} concurrent clients on 127.0.0.1")
    print(f"this disk's fsync after a 4 KiB write (the floor under every commit): p50 "
          f"{percentile(disk, 0.5) * 1e3:.2f} ms, p99 {percentile(disk, 0.99) * 1e3:.2f} ms")
    print(f"answers stored: {stored} of {len(answer_lat)} acknowledged")
    print(f"answer endpoint:  {answers_rate:8.0f} answers/s  p50 "
          f"{percentile(answer_lat, 0.5) * 1e3:6.2f} ms  p99 "
          f"{percentile(answer_lat, 0.99) * 1e3:6.2f} ms")
    print(f"hello endpoint:   {hello_rate:8.0f} requests/s p50 "
          f"{percentile(hello_lat, 0.5) * 1e3:6.2f} ms  p99 "
          f"{percentile(hello_lat, 0.99) * 1e3:6.2f} ms")
    print(f"answers / hello: {answers_rate / hello_rate:.2f}")
    answer_ms, hello_ms = answer_cpu / len(answer_lat) * 1e3, hello_cpu / len(hello_lat) * 1e3
    print(f"server CPU (every process and thread of it): {answer_ms:.3f} ms per answer, "
          f"{hello_ms:.3f} ms per hello-world request; hello / answer: "
          f"{hello_ms / answer_ms:.2f}")
    print(f"the answer step alone (one thread, no HTTP, {3 * IN_PROCESS_SESSIONS} answers): "
          f"{one_answer * 1e3:.2f} ms per answer")
    print(f"kill -9 round: {killed[0]} answers acknowledged before the server was killed, "
          f"{killed[1]} of them lost")
    if killed[1]:
        sys.exit(1)


if __name__ == "__main__":
    main()
