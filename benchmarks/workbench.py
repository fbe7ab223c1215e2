"""Speed of the workbench: the live feedback after an edit, and the participants' answer
latency while an agent trains in the background of the same server.

    python benchmarks/workbench.py [--corpus FILE] [--rounds 3] [--clients 4]

1. Live feedback: on the study server's application (a real SQLite file, Flask's test
   client, no sockets), each edit is sent as the page sends it (``POST .../edit``) and the
   page it was made on is fetched again, as the page does; that page shows the verdict per
   condition, so the time from sending the edit to having that page is the feedback. The
   agent page (the same verdicts, with the three rollouts as replays for the player) is
   timed after each edit too. Edits: remove Withdraw Money's mapping, restore it, merge two
   events, rename one, change the minimum event size (re-clusters), restore a version.
   The first derivation (cold: tables built, compiled code loaded) is reported apart.
2. Training beside a study: a real ``quixote serve`` process; ``--clients`` scripted
   participants answer at a steady pace (one answer each per 50 ms) before and while the
   server trains an agent with the paper's Q-learning (200,000 episodes) for a workbench
   project; the answer latencies of both phases are compared.
"""

from __future__ import annotations

import argparse
import io
import json
import socket
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from serve import (  # noqa: E402 - the study benchmark's helpers
    SECRET,
    TOKEN,
    answer_requests,
    encode_request,
    make_replays,
    percentile,
    prepare_sessions,
    read_response,
    start_server,
)

DATA = Path(__file__).resolve().parents[1] / "agents" / "data"


def default_corpus() -> Path:
    """The free-text corpus when the pipeline can read it, else the clean corpus."""
    from study_server.workbench.learning import pipeline_modules

    ready = all(pipeline_modules()[m] for m in ("reading", "clustering"))
    return DATA / ("pharmacy_world_stories.txt" if ready else "stories.jsonl")


def feedback(folder: Path, replays: Path, corpus: Path, rounds: int) -> None:
    from study_server import create_app

    app = create_app({"INSTANCE_PATH": folder / "feedback", "REPLAYS": str(replays),
                      "SECRET_KEY": SECRET, "RESEARCHER_TOKEN": TOKEN})
    client = app.test_client()
    auth = {"Authorization": f"Bearer {TOKEN}"}
    root = "/researcher/workbench"
    project = client.post(f"{root}/api/projects", json={"name": "bench"},
                          headers=auth).get_json()["id"]
    began = time.perf_counter()
    done = client.post(f"{root}/api/p/{project}/upload", headers=auth,
                       content_type="multipart/form-data",
                       data={"file": (io.BytesIO(corpus.read_bytes()), corpus.name),
                             "base": "1"}).get_json()
    page = client.get(f"{root}/p/{project}/agent", headers=auth)
    cold = time.perf_counter() - began
    assert page.status_code == 200 and "version" in done, done
    view = client.get(f"{root}/api/p/{project}", headers=auth).get_json()["learned"]
    by_label = {label: m["event"] for m in view["mapping"] for label in m["choice"]}
    withdraw, leave, home = (by_label["Withdraw money"], by_label["Go outside Pharmacy"],
                             by_label["Go inside House"])
    print(f"corpus {corpus.name}: {len(view['stories'])} stories, {len(view['events'])} "
          f"events, tree {view['tree_nodes']} nodes")
    print(f"first upload to verdict (cold: tables, compiled code): {cold:.2f} s")
    size = view["thresholds"]["min_event_size"]
    times: dict[str, list[float]] = {}
    for round_ in range(rounds):
        version = done["version"]
        edits = [("remove Withdraw Money's mapping", "mapping",
                  {"op": "map", "event": withdraw, "actions": []}),
                 ("restore it", "mapping", {"op": "map", "event": withdraw, "actions": None}),
                 ("merge two events", "events", {"op": "merge", "events": [leave, home]}),
                 ("rename an event", "events", {"op": "rename", "event": leave,
                                                "name": f"Going home {round_}"}),
                 ("minimum event size", "graph", {"op": "thresholds",
                                                  "values": {"min_event_size": size + 1}}),
                 ("restore a version", "versions", {"op": "restore", "version": version})]
        for name, where, edit in edits:
            began = time.perf_counter()
            done = client.post(f"{root}/api/p/{project}/edit", headers=auth,
                               json={"base": done["version"], "edit": edit}).get_json()
            page = client.get(f"{root}/p/{project}/{where}", headers=auth)
            times.setdefault(name, []).append(time.perf_counter() - began)
            assert "version" in done and page.status_code == 200, done
            began = time.perf_counter()
            assert client.get(f"{root}/p/{project}/agent", headers=auth).status_code == 200
            times.setdefault("(then the agent page, replays made)", []).append(
                time.perf_counter() - began)
    print(f"edit -> the page again, with the verdicts, {rounds} rounds (median / max, s):")
    for name, values in times.items():
        print(f"  {name:<38} {statistics.median(values):.3f} / {max(values):.3f}")
    every = sorted(v for name, values in times.items() for v in values
                   if not name.startswith("("))
    print(f"  {'every edit':<38} {statistics.median(every):.3f} / {every[-1]:.3f}")
    app.extensions["quixote"].engine.dispose()


def _pace(port: int, requests: list, stop: threading.Event, out: list) -> None:
    """Send answers one per 50 ms; record (sent at, latency)."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=60)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    buffer = b""
    for request in requests:
        if stop.is_set():
            break
        began = time.perf_counter()
        sock.sendall(encode_request(*request))
        status, buffer = read_response(sock, buffer)
        if status != 200:
            raise RuntimeError(f"answer refused: HTTP {status}")
        out.append((time.time(), time.perf_counter() - began))
        time.sleep(max(0.0, 0.05 - (time.perf_counter() - began)))
    sock.close()


def _api(port: int, method: str, path: str, body: dict | None = None) -> dict:
    import http.client

    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
    headers = {"Authorization": f"Bearer {TOKEN}", "Content-Type": "application/json"}
    connection.request(method, path, body=json.dumps(body) if body is not None else None,
                       headers=headers)
    response = connection.getresponse()
    data = json.loads(response.read())
    connection.close()
    if response.status >= 400:
        raise RuntimeError(f"{method} {path}: {response.status} {data}")
    return data


def training_beside_a_study(folder: Path, replays: Path, corpus: Path, clients: int,
                            baseline_seconds: float) -> None:
    database = folder / "study.sqlite3"
    sessions = prepare_sessions(folder, replays, database, clients * 250)
    process, port = start_server(folder, replays, database, threads=32)
    try:
        root = "/researcher/workbench/api"
        project = _api(port, "POST", f"{root}/projects", {"name": "bench"})["id"]
        _api(port, "POST", f"{root}/p/{project}/edit",
             {"base": 1, "edit": {"op": "stories", "text": corpus.read_text("utf-8"),
                                  "format": "auto", "source": corpus.name}})
        _api(port, "GET", f"{root}/p/{project}")  # derive once: the verdict is cached
        requests = answer_requests(sessions)
        share = len(requests) // clients
        out: list[list] = [[] for _ in range(clients)]
        stop = threading.Event()
        threads = [threading.Thread(target=_pace, args=(port, requests[i * share:(i + 1) * share],
                                                        stop, out[i])) for i in range(clients)]
        for thread in threads:
            thread.start()
        time.sleep(baseline_seconds)
        trained_from = time.time()
        job = _api(port, "POST", f"{root}/p/{project}/train", {"episodes": 200_000})
        while job["status"] in ("queued", "running"):
            time.sleep(0.2)
            job = _api(port, "GET", f"{root}/jobs/{job['id']}")
        trained_to = time.time()
        stop.set()
        for thread in threads:
            thread.join()
    finally:
        process.terminate()
        process.wait(timeout=30)
    samples = [s for client in out for s in client]
    before = sorted(lat for at, lat in samples if at < trained_from)
    during = sorted(lat for at, lat in samples if trained_from <= at <= trained_to)
    print(f"\n{clients} participants answering every 50 ms each; an agent trained "
          f"({job['status']}: {job['message']}) in {trained_to - trained_from:.1f} s:")
    for name, values in (("before training", before), ("while training", during)):
        print(f"  {name:<16} {len(values):>5} answers, p50 {1000 * percentile(values, 0.5):.1f} "
              f"ms, p99 {1000 * percentile(values, 0.99):.1f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=None,
                        help="stories to upload (default: the free-text corpus when the "
                             "pipeline can read it, else the clean corpus)")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--clients", type=int, default=4)
    parser.add_argument("--baseline-seconds", type=float, default=8.0)
    args = parser.parse_args()
    corpus = args.corpus or default_corpus()
    with tempfile.TemporaryDirectory(prefix="quixote-workbench-bench-") as scratch:
        folder = Path(scratch)
        replays = make_replays(folder)
        feedback(folder, replays, corpus, args.rounds)
        training_beside_a_study(folder, replays, corpus, args.clients, args.baseline_seconds)


if __name__ == "__main__":
    main()
