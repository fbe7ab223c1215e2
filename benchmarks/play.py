"""Speed of the play phase: how fast a step is acknowledged (applied with the world's rules
and committed, SQLite WAL with synchronous=FULL, the study's group commit) with 100 players
at once on loopback.

    python benchmarks/play.py [--players 100] [--steps 120] [--think-ms 200] [--threads 32]

Sessions already at the play phase (consented, play started, condition balanced) are written
straight into the database first; the timed part is only HTTP requests to a real
``quixote serve`` process with a play-only design. Each player sends its steps one after
another on one keep-alive connection (``Go outside``, then east and west), waiting for each
acknowledgement and then ``--think-ms`` (a person presses a key a few times a second;
``--think-ms 0`` sends flat out, which measures the server saturated rather than people
playing). Players run as threads in a few client processes, so that on a small machine the
server gets the CPU. Prints the acknowledgement latency (p50, p99, max), the steps per
second, that every acknowledged step is stored, and the disk's own fsync latency (every
acknowledged step waits for one commit, so for at least one fsync).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import socket
import sqlite3
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from serve import SECRET, TOKEN, encode_request, percentile, read_response, start_server  # noqa: E402

CLIENT_PROCESSES = 4


def prepare_players(folder: Path, database: Path, design: Path, count: int) -> list[dict]:
    """``count`` sessions in the play phase with a started play each; their cookies."""
    from agents.rules import initial_state
    from study_server import create_app
    from study_server.db import now_iso, write_transaction
    from study_server.phases.play import _world
    from study_server.play import encode_state
    from study_server.schema import plays, sessions

    app = create_app({"INSTANCE_PATH": folder / "instance", "DESIGN": design,
                      "DATABASE_URL": f"sqlite:///{database}", "SECRET_KEY": SECRET,
                      "RESEARCHER_TOKEN": TOKEN, "REPLAYS": str(folder)})
    journey = app.extensions["quixote"]
    signer = app.session_interface.get_signing_serializer(app)
    start = encode_state(initial_state(_world()))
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
                {"sid": sid, "csrf_token": csrf}), "csrf": csrf, "play": play_id})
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
    while time.time() < start_at:
        time.sleep(0.001)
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
    port, per_player, think, start_at = job
    out: list = []
    threads = [threading.Thread(target=_player, args=(port, r, think, start_at, out))
               for r in per_player]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    if len(out) != len(per_player):
        raise RuntimeError("a player failed; see the server log")
    return out


def fsync_latency(folder: Path, count: int = 200) -> list[float]:
    """Seconds of ``fsync`` after a 4 KiB write, ``count`` times: the disk's own floor under
    every durable acknowledgement."""
    import os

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--players", type=int, default=100)
    parser.add_argument("--steps", type=int, default=120, help="steps per player")
    parser.add_argument("--think-ms", type=float, default=200.0,
                        help="pause after each acknowledgement (0: flat out)")
    parser.add_argument("--threads", type=int, default=32, help="server threads")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(dir=Path.cwd()) as tmp:  # on the project's disk
        folder = Path(tmp)
        database = folder / "play.sqlite3"
        design = folder / "design.toml"
        design.write_text('[study]\nphases = ["play"]\n')
        disk = fsync_latency(folder)
        players = prepare_players(folder, database, design, args.players)
        process, port = start_server(folder, folder, f"sqlite:///{database}", args.threads,
                                     ("--config", str(design)))
        try:
            jobs = []
            start_at = time.time() + 1.0
            for k in range(CLIENT_PROCESSES):
                mine = [step_requests(p, args.steps) for p in players[k::CLIENT_PROCESSES]]
                jobs.append((port, mine, args.think_ms / 1000, start_at))
            with multiprocessing.get_context("spawn").Pool(CLIENT_PROCESSES) as pool:
                results = [r for chunk in pool.map(_client_process, jobs) for r in chunk]
        finally:
            process.terminate()
            process.wait(timeout=30)
        ended = max(r[1] for r in results)
        latencies = sorted(x for r in results for x in r[0])
        with sqlite3.connect(database) as connection:
            stored = connection.execute("SELECT count(*) FROM play_steps").fetchone()[0]
    elapsed = ended - start_at
    print(f"server: waitress, {args.threads} threads; SQLite WAL, synchronous=FULL; "
          f"{args.players} players at once on 127.0.0.1, {args.steps} steps each, "
          f"{args.think_ms:g} ms between a step's acknowledgement and the next")
    print(f"steps stored: {stored} of {len(latencies)} acknowledged; "
          f"{len(latencies) / elapsed:.0f} steps/s")
    print(f"the disk's fsync alone: p50 {percentile(disk, 0.5) * 1e3:.2f} ms  "
          f"p99 {percentile(disk, 0.99) * 1e3:.2f} ms")
    print(f"step acknowledgement: p50 {percentile(latencies, 0.5) * 1e3:.2f} ms  "
          f"p99 {percentile(latencies, 0.99) * 1e3:.2f} ms  max {latencies[-1] * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
