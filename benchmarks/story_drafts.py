"""Speed of the writing phase's draft saves: many participants typing at once, each save of
a ten-sentence draft committed (SQLite WAL, synchronous=FULL) before it is acknowledged.

    python benchmarks/story_drafts.py [--clients 32] [--saves-per-client 150] [--threads 32]

Sessions in the writing phase (an empty draft each) are written straight into the
database; the timed part is only HTTP requests to a real ``quixote serve`` process on a
story-writing design, each client one keep-alive connection saving its sessions' drafts one
after another (each save names the revision the previous one returned). The page saves a
draft 0.6 s after the participant stops typing, so a participant sends at most about two
saves a second; the figure says how many participants typing at once one server carries.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sqlite3
import tempfile
from pathlib import Path

from serve import SECRET, TOKEN, percentile, run_phase, start_server

DRAFT = ["Sam woke up with a sore throat.", "Sam put on a coat.", "Sam walked to the clinic.",
         "The nurse checked Sam's temperature.", "Sam went to the doctor's office.",
         "The doctor examined Sam.", "The doctor gave Sam a prescription.",
         "Sam walked to the pharmacy.", "Sam paid for the medicine.", "Sam went home."]
SESSIONS_PER_CLIENT = 5


def prepare_sessions(folder: Path, database: Path, count: int) -> tuple[Path, list[dict]]:
    """A story-writing design and ``count`` sessions writing; their cookies."""
    from study_server import create_app
    from study_server.phases.writing.storage import stories
    from study_server.storage.db import now_iso, write_transaction
    from study_server.storage.tables import sessions

    design = folder / "writing.toml"
    design.write_text('[study]\nphases = ["writing"]\n')
    app = create_app({"DESIGN": design, "INSTANCE_PATH": folder / "instance",
                      "DATABASE_URL": f"sqlite:///{database}", "SECRET_KEY": SECRET,
                      "RESEARCHER_TOKEN": TOKEN})
    journey = app.extensions["quixote"]
    signer = app.session_interface.get_signing_serializer(app)
    now = now_iso()
    clients = []
    with write_transaction(journey.engine) as connection:
        for n in range(count):
            sid, csrf = f"bench{n:06d}", f"csrf{n:06d}"
            connection.execute(sessions.insert().values(
                id=sid, participant=sid, preview=False, state="writing", created_at=now,
                updated_at=now, consent_version="1", design_sha256=journey.design.sha256))
            connection.execute(stories.insert().values(
                session_id=sid, draft=[], revision=0, started_at=now,
                design_sha256=journey.design.sha256, consent_version="1"))
            clients.append({"cookie": "study_session=" + signer.dumps(
                {"sid": sid, "csrf_token": csrf}), "csrf": csrf})
    journey.engine.dispose()
    return design, clients


def draft_requests(clients: list[dict], saves: int) -> list:
    """``saves`` draft saves spread over the given sessions, each session's in order, the
    draft growing by a sentence a save (up to the whole ten)."""
    requests = []
    for save in range(saves):
        client = clients[save % len(clients)]
        revision = save // len(clients)
        headers = {"Cookie": client["cookie"], "X-CSRF-Token": client["csrf"],
                   "Content-Type": "application/json"}
        body = {"lines": DRAFT[: 1 + revision % len(DRAFT)], "revision": revision}
        requests.append(("POST", "/api/story/draft", json.dumps(body), headers))
    return requests


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=32)
    parser.add_argument("--saves-per-client", type=int, default=150)
    parser.add_argument("--threads", type=int, default=32, help="server threads")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(dir=Path.cwd()) as tmp:  # on the project's disk
        folder = Path(tmp)
        database = folder / "bench.sqlite3"
        design, clients = prepare_sessions(folder, database,
                                           args.clients * SESSIONS_PER_CLIENT)
        process, port = start_server(folder, folder, f"sqlite:///{database}", args.threads,
                                     ("--config", str(design)))
        try:
            with multiprocessing.get_context("spawn").Pool(args.clients) as pool:
                per_client = [draft_requests(clients[i::args.clients], args.saves_per_client)
                              for i in range(args.clients)]
                elapsed, latencies, _ = run_phase(pool, port, per_client, process.pid)
        finally:
            process.terminate()
            process.wait(timeout=30)
        with sqlite3.connect(database) as connection:
            stored = connection.execute("SELECT sum(revision) FROM stories").fetchone()[0]
            mode = connection.execute("PRAGMA journal_mode").fetchone()[0]
    rate = len(latencies) / elapsed
    print(f"server: waitress, {args.threads} threads; SQLite {mode}, synchronous=FULL; "
          f"{args.clients} concurrent clients on 127.0.0.1")
    print(f"draft saves stored: {stored} of {len(latencies)} acknowledged")
    print(f"draft endpoint: {rate:8.0f} saves/s  p50 {percentile(latencies, 0.5) * 1e3:6.2f} "
          f"ms  p99 {percentile(latencies, 0.99) * 1e3:6.2f} ms")


if __name__ == "__main__":
    main()
