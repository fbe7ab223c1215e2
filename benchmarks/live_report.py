"""Speed of the researcher's live report: its first load and the next ones at a study's size.

    python benchmarks/live_report.py [--answers 300] [--profile]

On the study server's application (a real SQLite file, the shipped analysis settings,
Flask's test client, no sockets), ``--answers`` answers are given by scripted participants
(three each, at 1,000 steps per second so no one waits for a replay), as a study would have
them when its researcher first opens the report. Then, in wall time: the report page's
first load, the next load, and the load right after one more participant's three answers
(as the page's refresh meets them); with the load average, as the machine may be shared.
Twice: with the report made on demand (an application as ``create_app`` makes it, as the
server did before), then as ``quixote serve`` makes it (the report made in the background
as answers arrive, from the researcher's first visit on; the first load of the report comes
once the background has made it, as a researcher opening the page a while into the study
finds it). ``--profile`` prints where the first
on-demand load's time goes (cProfile, the 25 most expensive calls by cumulative time).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from serve import SECRET, TOKEN, make_replays  # noqa: E402 - the study benchmark's helpers

RESEARCHER = {"Authorization": f"Bearer {TOKEN}"}


def _app(folder: Path, replays: Path, background: bool):
    """The study server's application with fast replays (``background``: as ``quixote
    serve`` makes it, the live report made as answers arrive)."""
    from study_server import create_app

    folder.mkdir(parents=True, exist_ok=True)
    design = folder / "design.toml"
    design.write_text("[stimulus]\nplayback_speed = 1000.0\n")
    return create_app({"INSTANCE_PATH": folder / "instance", "REPLAYS": str(replays),
                       "DESIGN": design, "SECRET_KEY": SECRET, "RESEARCHER_TOKEN": TOKEN,
                       "NEW_SESSIONS_PER_ADDRESS": 0, "LIVE_REPORT_BACKGROUND": background,
                       "LIVE_REPORT_INTERVAL": 1.0})


def participate(app, name: str) -> None:
    """One participant: consent, and every comparison watched and answered."""
    import re

    client = app.test_client()
    client.get(f"/?PROLIFIC_PID={name}")
    page = client.get("/study").get_data(as_text=True)
    csrf = re.search(r'name="csrf-token" content="([^"]+)"', page).group(1)
    client.post("/consent", data={"csrf_token": csrf, "choice": "agree"})
    client.post("/begin", data={"csrf_token": csrf})
    headers = {"X-CSRF-Token": csrf}
    for answer in ("first", "second", "both"):
        token = client.get("/api/state").get_json()["comparison"]
        payload = client.get(f"/api/comparisons/{token}").get_json()
        for replay, view in enumerate(payload["replays"], start=1):
            seconds = len(view["steps"]) / payload["stimulus"]["speed"]
            client.post(f"/api/comparisons/{token}/ended", headers=headers,
                        json={"replay": replay, "watch_seconds": seconds})
        reply = client.post(f"/api/comparisons/{token}/answer", headers=headers,
                            json={"answer": answer})
        assert reply.status_code == 200, reply.get_data(as_text=True)


def load(client) -> float:
    """Seconds to get the report page."""
    began = time.perf_counter()
    reply = client.get("/researcher/analysis/", headers=RESEARCHER)
    seconds = time.perf_counter() - began
    assert reply.status_code == 200 and b"Answers counted" in reply.data, reply.data[:300]
    return seconds


def made(app, answers: int) -> float:
    """Wait until the background has made the report of ``answers`` answers; seconds."""
    reports = app.extensions["quixote_live_reports"]
    began = time.perf_counter()
    while (reports.latest_key() or (-1,))[0] != answers:
        time.sleep(0.05)
    return time.perf_counter() - began


def run(folder: Path, replays: Path, answers: int, background: bool, profile: bool) -> None:
    """One study of ``answers`` answers, its report's loads timed and printed."""
    app = _app(folder, replays, background)
    client = app.test_client()
    # the researcher opens the study's overview first, which starts the background reports
    assert client.get("/researcher/", headers=RESEARCHER).status_code == 200
    people = -(-answers // 3)
    for n in range(people):
        participate(app, f"bench{n:05d}")
    print(f"{'background' if background else 'on demand'}: {3 * people} answers; load "
          f"average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if background:
        print(f"  made in the background {made(app, 3 * people):7.3f} s after the last answer")
    profiler = cProfile.Profile() if profile else None
    if profiler:
        profiler.enable()
    first = load(client)
    if profiler:
        profiler.disable()
    print(f"  first load   {first:7.3f} s")
    print(f"  next load    {load(client):7.3f} s")
    participate(app, "late")
    print(f"  after 3 more {load(client):7.3f} s"
          + (" (the report before them, said as such)" if background else ""))
    if background:
        print(f"  made in the background {made(app, 3 * people + 3):7.3f} s after them")
        app.extensions["quixote_live_reports"].stop()
    print(f"  load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if profiler:
        pstats.Stats(profiler).sort_stats("cumulative").print_stats(25)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--answers", type=int, default=300)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as work:
        folder = Path(work)
        replays = make_replays(folder)
        run(folder / "on-demand", replays, args.answers, False, args.profile)
        run(folder / "background", replays, args.answers, True, False)


if __name__ == "__main__":
    main()
