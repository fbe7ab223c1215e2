"""Speed of the workbench: the live feedback after an edit, and the participants' answer
latency while an agent trains in the background of the same server.

    python benchmarks/workbench.py [--corpus FILE] [--rounds 3] [--clients 4] [--feedback-only]

1. Live feedback: on the study server's application as ``quixote serve`` makes it (a real
   SQLite file, Flask's test client, no sockets; the workbench warms up in the background
   when first opened), each edit is sent as the page sends it (``POST .../edit``) and the
   page it was made on is fetched again, as the page does; that page shows the verdict per
   condition, so the time from sending the edit to having that page is the feedback. The
   plot graph's picture (which that page then loads) and the agent page (the same verdicts,
   with the three rollouts as replays for the player) are timed apart. Every kind of edit:
   rename, a mapping removed and restored, merge, split, move a sentence, discard, the
   precedence confidence (re-orders), the minimum event size (re-clusters), restoring a
   version; first the first of each kind after the start (and the upload), then
   ``--rounds`` more rounds whose names and thresholds are new, then the first of each kind
   after a restart of the server on the same database. Wall time and the process's CPU
   time (the machine may be shared), and the load average.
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
from machine_load import load_average  # noqa: E402 - beside this script
from process_cpu import process_seconds  # noqa: E402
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


def _app(folder: Path, replays: Path):
    """The study server's application as ``quixote serve`` makes it (warming up)."""
    from study_server import create_app

    return create_app({"INSTANCE_PATH": folder / "feedback", "REPLAYS": str(replays),
                       "SECRET_KEY": SECRET, "RESEARCHER_TOKEN": TOKEN,
                       "WORKBENCH_WARM_UP": True})


def _warmed(app, began: float) -> str:
    """Wait for the warm-up; what it took."""
    thread = app.extensions["workbench"].warming
    thread.join()
    return f"{time.perf_counter() - began:.2f} s"


def _round_edits(ids: dict, round_: int) -> list[tuple[str, str, dict]]:
    """(kind, the page it is made on, edit) of one round: every event edit, threshold and
    mapping choice; each round's names (and minimum size) are new, so nothing it derives
    was derived before, except "restore it" and "restore a version", which go back to
    states that were."""
    r = round_
    return [
        ("rename an event", "events", {"op": "rename", "event": ids["rename"],
                                       "name": f"Going home {r}"}),
        ("remove Withdraw Money's mapping", "mapping",
         {"op": "map", "event": ids["withdraw"], "actions": []}),
        ("restore it (solved before)", "mapping",
         {"op": "map", "event": ids["withdraw"], "actions": None}),
        ("merge two events", "events", {"op": "merge", "events": [ids["leave"], ids["home"]],
                                        "name": f"Leave for home {r}"}),
        ("split an event", "events", {"op": "split", "event": ids["split"],
                                      "sentences": ids["split_off"], "name": f"Cash {r}"}),
        ("move a sentence", "events", {"op": "move", "sentence": ids["moved"],
                                       "to": ids["split"]}),
        ("discard an event", "events", {"op": "discard", "event": f"Cash {r}"}),
        ("precedence confidence (re-orders)", "graph",
         {"op": "thresholds", "values": {"precedence_confidence": 0.95 - 0.02 * r}}),
        ("minimum event size (re-clusters)", "graph",
         {"op": "thresholds", "values": {"min_event_size": ids["size"] + 1 + r}}),
        ("restore a version (derived before)", "versions",
         {"op": "restore", "version": ids["version"]}),
    ]


def _timed_round(client, project: int, version: int, edits, times: dict) -> int:
    """Send each edit as the page does and fetch that page again, which shows the three
    verdicts: the time until the researcher sees the effect. On the plot graph's page,
    the picture it then loads is timed apart, as is the agent page (with its replays)."""
    auth = {"Authorization": f"Bearer {TOKEN}"}
    root = f"/researcher/workbench/p/{project}"
    for name, where, edit in edits:
        began, cpu = time.perf_counter(), time.process_time()
        done = client.post(f"/researcher/workbench/api/p/{project}/edit", headers=auth,
                           json={"base": version, "edit": edit}).get_json()
        assert "version" in done, (name, done)
        version = done["version"]
        page = client.get(f"{root}/{where}", headers=auth)
        assert page.status_code == 200, (name, page.status_code)
        times.setdefault(name, []).append((time.perf_counter() - began,
                                           time.process_time() - cpu))
        if where == "graph":  # the browser asks for the picture once it has the page
            began, cpu = time.perf_counter(), time.process_time()
            assert client.get(f"{root}/graph.svg", headers=auth).status_code == 200
            times.setdefault("(then the plot graph's picture, drawn)", []).append(
                (time.perf_counter() - began, time.process_time() - cpu))
        began, cpu = time.perf_counter(), time.process_time()
        assert client.get(f"{root}/agent", headers=auth).status_code == 200
        times.setdefault("(then the agent page, replays made)", []).append(
            (time.perf_counter() - began, time.process_time() - cpu))
    return version


def _edit_ids(client, project: int, version: int) -> dict:
    """The events the edits of :func:`_round_edits` are made on: each the event mapped to
    the action it is named for here, else (a corpus learnt otherwise) the largest event not
    yet chosen that is large enough for its edits."""
    auth = {"Authorization": f"Bearer {TOKEN}"}
    view = client.get(f"/researcher/workbench/api/p/{project}", headers=auth).get_json()
    learned = view["learned"]
    by_label = {label: m["event"] for m in learned["mapping"] for label in m["choice"]}
    ids = {e["name"]: [i for g in e["sentences"] for i in g["ids"]] for e in learned["events"]}
    largest_first = sorted(ids, key=lambda name: -len(ids[name]))
    chosen: list[str] = []

    def choose(*labels: str, size: int = 1) -> str:
        for name in [by_label.get(label) for label in labels] + largest_first:
            if name is not None and name not in chosen and len(ids[name]) >= size:
                chosen.append(name)
                return name
        raise ValueError(f"no event left for an edit of {labels!r}")

    withdraw = choose("Withdraw money", size=3)  # split, then a sentence moved into it
    leave, home = choose("Go outside Pharmacy"), choose("Go inside House")
    rename = choose("Go outside Bank")
    buy = choose("Purchase weak drugs", "Purchase strong drugs", size=2)
    return {"withdraw": withdraw, "leave": leave, "home": home, "rename": rename,
            "split": withdraw, "split_off": ids[withdraw][:2], "moved": ids[buy][0],
            "size": learned["thresholds"]["min_event_size"], "version": version}


def _print_times(title: str, times: dict) -> list[float]:
    """Print each kind's wall time (one, or median / max) and its CPU time (median): the
    machine is shared, so the CPU time says what the edit costs, the wall time what the
    researcher waited."""
    print(title)
    for name, values in times.items():
        wall = [w for w, _ in values]
        cpu = statistics.median(c for _, c in values)
        figure = (f"{wall[0]:.3f}" if len(wall) == 1 else
                  f"{statistics.median(wall):.3f} / {max(wall):.3f}")
        print(f"  {name:<38} {figure:>13}   (CPU {cpu:.3f})")
    return [w for name, values in times.items() if not name.startswith("(")
            for w, _ in values]


def feedback(folder: Path, replays: Path, corpus: Path, rounds: int) -> None:
    """Time every kind of edit: the first of each after a start, then ``rounds`` more,
    then the first of each again after a restart of the server on the same database."""
    auth = {"Authorization": f"Bearer {TOKEN}"}
    root = "/researcher/workbench"
    began = time.perf_counter()
    app = _app(folder, replays)
    client = app.test_client()
    assert client.get(f"{root}/", headers=auth).status_code == 200  # starts the warm-up
    print(f"server start, empty database: the warm-up (in the background, from the first "
          f"workbench page) took {_warmed(app, began)}")
    project = client.post(f"{root}/api/projects", json={"name": "bench"},
                          headers=auth).get_json()["id"]
    began = time.perf_counter()
    done = client.post(f"{root}/api/p/{project}/upload", headers=auth,
                       content_type="multipart/form-data",
                       data={"file": (io.BytesIO(corpus.read_bytes()), corpus.name),
                             "base": "1"}).get_json()
    assert "version" in done, done
    assert client.get(f"{root}/p/{project}/stories", headers=auth).status_code == 200
    upload = time.perf_counter() - began
    ids = _edit_ids(client, project, done["version"])
    view = client.get(f"{root}/api/p/{project}", headers=auth).get_json()["learned"]
    print(f"corpus {corpus.name}: {len(view['stories'])} stories, {len(view['events'])} "
          f"events, tree {view['tree_nodes']} nodes")
    print(f"upload (new stories: read, parsed, clustered, ordered, matched, solved) to "
          f"its page: {upload:.2f} s")
    first: dict[str, list[float]] = {}
    version = _timed_round(client, project, done["version"], _round_edits(ids, 0), first)
    every = _print_times("edit -> its page again, with the verdicts (s); the first of each "
                         "kind since the start:", first)
    again: dict[str, list[float]] = {}
    for round_ in range(1, rounds + 1):
        version = _timed_round(client, project, version, _round_edits(ids, round_), again)
    every += _print_times(f"the next {rounds} rounds (median / max, s):", again)
    app.extensions["quixote"].engine.dispose()
    app.extensions["workbench"].engine.dispose()

    began = time.perf_counter()
    app = _app(folder, replays)  # a restart: the project is in the database
    client = app.test_client()
    print(f"restart: the warm-up (from the start, with the project's latest version) took "
          f"{_warmed(app, began)}")
    restarted: dict[str, list[float]] = {}
    _timed_round(client, project, version, _round_edits(ids, rounds + 1), restarted)
    every += _print_times("the first of each kind after the restart (s):", restarted)
    every.sort()
    print(f"  {'every edit':<38} {statistics.median(every):.3f} / {every[-1]:.3f} "
          "(median / max)")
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


def _wait_idle(pid: int, timeout: float = 60.0) -> None:
    """Wait until process ``pid`` uses under 5 % of a core over half a second."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        before = process_seconds(pid)
        time.sleep(0.5)
        if process_seconds(pid) - before < 0.025:
            return


def training_beside_a_study(folder: Path, replays: Path, corpus: Path, clients: int,
                            baseline_seconds: float) -> None:
    url = f"sqlite:///{folder / 'study.sqlite3'}"
    sessions = prepare_sessions(folder, replays, url, clients * 250)
    process, port = start_server(folder, replays, url, threads=32)
    try:
        root = "/researcher/workbench/api"
        project = _api(port, "POST", f"{root}/projects", {"name": "bench"})["id"]
        _api(port, "POST", f"{root}/p/{project}/edit",
             {"base": 1, "edit": {"op": "stories", "text": corpus.read_text("utf-8"),
                                  "format": "auto", "source": corpus.name}})
        _api(port, "GET", f"{root}/p/{project}")  # derive once: the verdict is cached
        _wait_idle(process.pid)  # the workbench's warm-up (once, when first opened) is done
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
    parser.add_argument("--feedback-only", action="store_true",
                        help="time the edits only, not training beside a study")
    args = parser.parse_args()
    corpus = args.corpus or default_corpus()
    with tempfile.TemporaryDirectory(prefix="quixote-workbench-bench-") as scratch:
        folder = Path(scratch)
        replays = make_replays(folder)
        print(f"load average (1, 5, 15 min) at the start: {load_average()}")
        feedback(folder, replays, corpus, args.rounds)
        print(f"load average after the edits: {load_average()}")
        if not args.feedback_only:
            training_beside_a_study(folder, replays, corpus, args.clients,
                                    args.baseline_seconds)
            print(f"load average at the end: {load_average()}")


if __name__ == "__main__":
    main()
