"""Speed of the play phase: how fast a step is acknowledged (applied with the world's rules
and committed, SQLite WAL with synchronous=FULL, the study's group commit) with 100 players
at once on loopback.

    python benchmarks/play.py [--players 100] [--steps 120] [--think-ms 200] [--threads N]
                              [--start-spread-ms MS] [--server auto|waitress|granian]
                              [--workers N]

Sessions already at the play phase (consented, play started, condition balanced) are written
straight into the database first; the timed part is only HTTP requests to a real
``quixote serve`` process with a play-only design. Each player sends its steps one after
another on one keep-alive connection (``Go outside``, then east and west), waiting for each
acknowledgement and then ``--think-ms`` (a person presses a key a few times a second;
``--think-ms 0`` sends flat out, which measures the server saturated rather than people
playing). Players join over the first ``--start-spread-ms`` (default: one think time),
evenly spaced, as people playing at once do not press their first key in the same
millisecond; ``--start-spread-ms 0`` sends every player's first step at the same instant (a
burst of 100 steps at once, which no single process absorbs in 20 ms). Players run as
threads in a few client processes, so that on a small machine the server gets the CPU.
``--server`` is passed to ``quixote serve`` (default ``auto``: granian where the
``granian`` extra is installed, else waitress); ``--workers N`` serves with gunicorn (N
processes of ``--threads`` threads) instead of ``quixote serve``. Prints the
acknowledgement latency (p50, p99, max; and the p99 from each player's 21st step on, after
the start), the steps per second, the server's CPU time per step, that every acknowledged
step is stored, the machine's CPU use and the share its hypervisor took for other machines
during the run (steal: on a shared virtual machine the latency swings with it), and the
disk's own fsync latency (every acknowledged step waits for one commit, so for at least one
fsync).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import socket
import sqlite3
import sys
import tempfile
import threading
import time
from pathlib import Path

from study_server.serving.listen import DEFAULT_THREADS

sys.path.insert(0, str(Path(__file__).resolve().parent))
from serve import (  # noqa: E402
    SECRET,
    TOKEN,
    add_server_argument,
    encode_request,
    fsync_latency,
    percentile,
    read_response,
    server_cpu_seconds,
    server_label,
    start_server,
    start_workers,
)

CLIENT_PROCESSES = 4
SETTLED_AFTER = 20
"""Steps of each player after which the start is over (the second p99 printed)."""


def prepare_players(folder: Path, database: Path, design: Path, count: int) -> list[dict]:
    """``count`` sessions in the play phase with a started play each; their cookies."""
    from agents.rules import initial_state
    from study_server import create_app
    from study_server.phases.play.steps import world
    from study_server.phases.play.storage import plays
    from study_server.phases.play.world_view import encode_state
    from study_server.storage.db import now_iso, write_transaction
    from study_server.storage.tables import sessions

    app = create_app({"INSTANCE_PATH": folder / "instance", "DESIGN": design,
                      "DATABASE_URL": f"sqlite:///{database}", "SECRET_KEY": SECRET,
                      "RESEARCHER_TOKEN": TOKEN, "REPLAYS": str(folder)})
    journey = app.extensions["quixote"]
    signer = app.session_interface.get_signing_serializer(app)
    start = encode_state(initial_state(world()))
    now = now_iso()
    players = []
    with write_transaction(journey.engine) as connection:
        for n in range(count):
            sid, csrf, play_id = f"player{n:05d}", f"csrf{n:05d}", f"play{n:05d}"
            connection.execute(sessions.insert().values(
                id=sid, participant=sid, preview=False, state="playing", created_at=now,
                updated_at=now, consent_version="1", design_sha256=journey.design.sha256))
            connection.execute(plays.insert().values(
                id=play_id, session_id=sid, condition=("C1", "C2", "C3")[n % 3],
                preview=False, state="playing", steps=0, step_limit=400, world_state=start,
                started_at=now, updated_at=now, design_sha256=journey.design.sha256))
            players.append({"cookie": "study_session=" + signer.dumps(
                {"sid": sid, "csrf_token": csrf, "_permanent": True}), "csrf": csrf,
                "play": play_id})  # a participant's cookie is permanent (30 days)
    journey.engine.dispose()
    return players


def step_requests(player: dict, steps: int) -> list:
    headers = {"Cookie": player["cookie"], "X-CSRF-Token": player["csrf"],
               "Content-Type": "application/json"}
    return [("POST", f"/api/plays/{player['play']}/steps",
             json.dumps({"step": n, "action": "Go outside" if n == 1 else
                         ("Move east" if n % 2 else "Move west")}), headers)
            for n in range(1, steps + 1)]


def _player(port, requests, think, start_at, out):
    encoded = [encode_request(*request) for request in requests]
    sock = socket.create_connection(("127.0.0.1", port), timeout=60)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    time.sleep(max(0.0, start_at - time.time()))
    buffer, latencies = b"", []
    for raw in encoded:
        began = time.perf_counter()
        sock.sendall(raw)
        status, buffer = read_response(sock, buffer)
        latencies.append(time.perf_counter() - began)
        if status != 200:
            raise RuntimeError(f"a step was refused: HTTP {status}")
        if think:
            time.sleep(think)
    sock.close()
    out.append((latencies, time.time()))


def _client_process(job):
    """One client process: its players as threads; every latency and the end time."""
    port, per_player, think, starts = job
    out: list = []
    threads = [threading.Thread(target=_player, args=(port, r, think, start_at, out))
               for r, start_at in zip(per_player, starts, strict=True)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    if len(out) != len(per_player):
        raise RuntimeError("a player failed; see the server log")
    return out


def cpu_times() -> list[int] | None:
    """The machine's CPU time so far by kind (Linux ``/proc/stat``: user, nice, system, idle,
    iowait, irq, softirq, steal, ...), or None elsewhere."""
    try:
        return [int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except (OSError, ValueError):
        return None


def busy_and_steal(before: list[int] | None, after: list[int] | None) -> str:
    """The share of the machine's CPU time in use, and the share the hypervisor took for other
    machines (steal): on a virtual machine, cores it did not get while the run waited."""
    if before is None or after is None:
        return "not measured here"
    spent = [b - a for a, b in zip(before, after, strict=False)]
    total = sum(spent) or 1
    return (f"busy {100 * (total - spent[3]) / total:.0f}%, "
            f"taken by the hypervisor (steal) {100 * spent[7] / total:.1f}%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--players", type=int, default=100)
    parser.add_argument("--steps", type=int, default=120, help="steps per player")
    parser.add_argument("--think-ms", type=float, default=200.0,
                        help="pause after each acknowledgement (0: flat out)")
    parser.add_argument("--threads", type=int, default=None,
                        help="server threads (per worker with --workers; default: the "
                             "server's)")
    add_server_argument(parser)
    parser.add_argument("--start-spread-ms", type=float, default=None,
                        help="players join evenly over this long (default: --think-ms; 0: "
                             "every first step at the same instant)")
    parser.add_argument("--workers", type=int, default=0,
                        help="serve with gunicorn, N worker processes (default: quixote "
                             "serve)")
    args = parser.parse_args()
    spread = (args.think_ms if args.start_spread_ms is None else args.start_spread_ms) / 1000
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(dir=Path.cwd()) as tmp:  # on the project's disk
        folder = Path(tmp)
        database = folder / "play.sqlite3"
        design = folder / "design.toml"
        # no floor on the time between steps: this measures the server, and --think-ms 0
        # sends steps sooner than the shipped design lets a person (play.min_step_seconds)
        design.write_text('[study]\nphases = ["play"]\n[play]\nmin_step_seconds = 0\n')
        disk = fsync_latency(folder)
        players = prepare_players(folder, database, design, args.players)
        url = f"sqlite:///{database}"
        if args.workers:
            os.environ["QUIXOTE_DESIGN"] = str(design)
            process, port = start_workers(folder, folder, url, args.workers,
                                          args.threads or DEFAULT_THREADS)
        else:
            process, port = start_server(folder, folder, url, args.threads,
                                         ("--config", str(design), "--server", args.server))
        try:
            jobs = []
            start_at = time.time() + 1.0
            starts = [start_at + spread * n / args.players for n in range(args.players)]
            for k in range(CLIENT_PROCESSES):
                mine = [step_requests(p, args.steps) for p in players[k::CLIENT_PROCESSES]]
                jobs.append((port, mine, args.think_ms / 1000, starts[k::CLIENT_PROCESSES]))
            cpu_before, machine_before = server_cpu_seconds(process.pid), cpu_times()
            with multiprocessing.get_context("spawn").Pool(CLIENT_PROCESSES) as pool:
                results = [r for chunk in pool.map(_client_process, jobs) for r in chunk]
            cpu = server_cpu_seconds(process.pid) - cpu_before
            machine = busy_and_steal(machine_before, cpu_times())
        finally:
            process.terminate()
            process.wait(timeout=30)
        ended = max(r[1] for r in results)
        latencies = sorted(x for r in results for x in r[0])
        settled = sorted(x for r in results for x in r[0][SETTLED_AFTER:])
        with sqlite3.connect(database) as connection:
            stored = connection.execute("SELECT count(*) FROM play_steps").fetchone()[0]
    elapsed = ended - start_at
    server = server_label(args.server, args.workers, args.threads)
    print(f"server: {server}; SQLite WAL, synchronous=FULL; "
          f"{args.players} players at once on 127.0.0.1 (joining over {spread * 1e3:g} ms), "
          f"{args.steps} steps each, {args.think_ms:g} ms between a step's acknowledgement "
          "and the next")
    print(f"steps stored: {stored} of {len(latencies)} acknowledged; "
          f"{len(latencies) / elapsed:.0f} steps/s; server CPU {cpu / len(latencies) * 1e3:.2f} "
          f"ms per step")
    print(f"load average (1 min): {load_before:.2f} before the run, {os.getloadavg()[0]:.2f} "
          "after it (the run's own processes included)")
    print(f"the machine's CPU during the run: {machine}")
    print(f"the disk's fsync alone: p50 {percentile(disk, 0.5) * 1e3:.2f} ms  "
          f"p99 {percentile(disk, 0.99) * 1e3:.2f} ms")
    print(f"step acknowledgement: p50 {percentile(latencies, 0.5) * 1e3:.2f} ms  "
          f"p99 {percentile(latencies, 0.99) * 1e3:.2f} ms  max {latencies[-1] * 1e3:.2f} ms")
    if settled:
        print(f"from each player's step {SETTLED_AFTER + 1} on: "
              f"p50 {percentile(settled, 0.5) * 1e3:.2f} ms  "
              f"p99 {percentile(settled, 0.99) * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
