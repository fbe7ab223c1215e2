"""Fixtures of the study server's tests: real replays of the three agents, an application
on a temporary SQLite database, scripted participants, and a server process on loopback."""

from __future__ import annotations

import hashlib
import http.client
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agents.policies import HumanPolicy, train_policy
from agents.rollout import rollout
from agents.scenario import Scenario
from replays.recording import replay_from_rollout
from replays.replay_format import write_replay
from study_server import create_app

CONDITIONS = ("C1", "C2", "C3")
SECRET = "test-secret-key-0123456789"
TOKEN = "test-researcher-token"
FAST_SPEED = 1000.0
"""Steps per second of the tests' studies unless a test names its own: every replay then
plays in well under the server's tolerance, so a scripted participant need not wait."""
NO_STEP_FLOOR = {"min_step_seconds": 0}
"""The ``[play]`` fields of the tests' studies unless a test names its own: a scripted player
sends its steps back to back, at no person's pace (the floor's own tests set one)."""


@pytest.fixture(scope="session")
def replay_dir(tmp_path_factory) -> Path:
    """Real replays of every agent x condition (exact solutions, the scripted human)."""
    scenario = Scenario()
    policies = {
        "quixote": train_policy(scenario, "quixote", solver="exact"),
        "baseline": train_policy(scenario, "baseline", solver="exact"),
        "human": HumanPolicy(scenario.story_mdp),
    }
    folder = tmp_path_factory.mktemp("replays")
    entries = []
    for agent, policy in policies.items():
        for condition in CONDITIONS:
            run = rollout(policy, condition, scenario.tree, scenario.mapping)
            replay = replay_from_rollout(run, scenario.world_map, seed=None if agent == "human"
                                         else 0, policy_hash=None, created_at=
                                         "2026-01-01T00:00:00Z")
            name = f"{agent}-{condition}.json"
            path = write_replay(replay, folder / name)
            entries.append({"agent": agent, "condition": condition, "file": name,
                            "sha256": hashlib.sha256(path.read_bytes()).hexdigest()})
    (folder / "manifest.json").write_text(json.dumps(
        {"format": "quixote-replay-manifest", "version": 1, "replays": entries}))
    return folder


RESTAURANT = Path(__file__).resolve().parents[2] / "agents" / "data" / "worlds" / "restaurant.toml"
"""Restaurant World's world file."""
RESTAURANT_CORPORA = Path(__file__).resolve().parents[2] / "benchmarks" / "corpora" / "restaurant"


def gold_events(story: dict) -> list[list[str]]:
    """A written story's gold events with their sentences, ``Other`` left out and a step
    told in several sentences in a row ("No table was free. We waited.") told once."""
    events: list[list[str]] = []
    for sentence in story["sentences"]:
        if sentence["event"] != "Other" and (not events or events[-1][0] != sentence["event"]):
            events.append([sentence["event"], sentence["text"]])
    return events


@pytest.fixture(scope="session")
def restaurant_scenario(tmp_path_factory) -> Scenario:
    """Restaurant World with the development restaurant corpus's gold stories and the
    hand-made gold mapping."""
    stories = tmp_path_factory.mktemp("restaurant-stories") / "gold_stories.jsonl"
    written = [json.loads(line) for line in (RESTAURANT_CORPORA / "dev" / "plain" /
                                             "stories.jsonl").read_text("utf-8").splitlines()]
    stories.write_text("".join(json.dumps({"story": s["story"], "events": gold_events(s)})
                               + "\n" for s in written), encoding="utf-8")
    return Scenario(world_path=RESTAURANT, stories_path=stories,
                    mapping_path=RESTAURANT_CORPORA / "gold_mapping.toml")


@pytest.fixture(scope="session")
def replay_files(replay_dir) -> dict[tuple[str, str], dict]:
    """``{(agent, condition): manifest entry}`` of the replay folder."""
    manifest = json.loads((replay_dir / "manifest.json").read_text())
    return {(e["agent"], e["condition"]): e for e in manifest["replays"]}


def write_design(folder: Path, name: str = "design.toml", **sections: dict) -> Path:
    """A design file overriding some fields of the shipped default."""
    lines = []
    for section, values in sections.items():
        lines.append(f"[{section}]")
        lines += [f"{key} = {json.dumps(value)}" for key, value in values.items()]
    path = folder / name
    path.write_text("\n".join(lines) + "\n")
    return path


def fast(sections: dict) -> dict:
    """``sections`` with the stimulus at :data:`FAST_SPEED` unless they name a speed, and
    plays with :data:`NO_STEP_FLOOR` unless they name a floor."""
    stimulus = {"playback_speed": FAST_SPEED, **sections.get("stimulus", {})}
    play = {**NO_STEP_FLOOR, **sections.get("play", {})}
    return {**sections, "stimulus": stimulus, "play": play}


@pytest.fixture
def make_app(tmp_path, replay_dir):
    """Build an application on a fresh instance folder; keyword arguments go to the design
    (played at :data:`FAST_SPEED` unless they set ``stimulus.playback_speed``, plays with no
    floor on the time between steps unless they set ``play.min_step_seconds``); ``config``
    adds application settings. No per-address limit on new sessions unless ``config`` sets
    one: every test client comes from the same address."""
    built = []

    def build(config: dict | None = None, **sections):
        design = write_design(tmp_path, **fast(sections))
        app = create_app({"DESIGN": design, "INSTANCE_PATH": tmp_path / "instance",
                          "REPLAYS": str(replay_dir), "SECRET_KEY": SECRET,
                          "RESEARCHER_TOKEN": TOKEN, "TESTING": True,
                          "NEW_SESSIONS_PER_ADDRESS": 0, **(config or {})})
        built.append(app)
        return app

    yield build
    for app in built:
        app.extensions["quixote"].engine.dispose()


@pytest.fixture
def workbench_researcher(make_app, kit):
    """An application whose workbench trains in the foreground (the test waits), a client
    logged in as the researcher, and the headers of its CSRF token."""
    app = make_app()
    app.extensions["workbench"].worker = None
    client = app.test_client()
    kit.log_in(client)
    csrf = kit.csrf_of(client.get("/researcher/workbench/").get_data(as_text=True))
    return app, client, {"X-CSRF-Token": csrf}


@pytest.fixture
def app(make_app):
    """The default study (balanced assignment) on a fresh SQLite database."""
    return make_app()


def csrf_of(html: str) -> str:
    """The CSRF token a page carries."""
    return re.search(r'name="csrf-token" content="([^"]+)"', html).group(1)


def log_in(client, token: str = TOKEN):
    """Log a test client in as the researcher through the login form (the token in the
    POST body, as a browser sends it); the login's response."""
    form = client.get("/researcher/login").get_data(as_text=True)
    return client.post("/researcher/login", data={"token": token, "csrf_token": csrf_of(form)})


def log_in_page(page, base: str, token: str = TOKEN) -> None:
    """Log a browser page in as the researcher: the token typed into the login form."""
    page.goto(f"{base}/researcher/login")
    page.fill("#token", token)
    page.click("button[type=submit]")
    page.wait_for_url(f"{base}/researcher/")


def replay_lengths(payload: dict) -> list[float]:
    """Seconds each replay of a comparison payload plays (its steps at the design's speed),
    as the page's player plays them."""
    return [len(view["steps"]) / payload["stimulus"]["speed"] for view in payload["replays"]]


class Participant:
    """A scripted participant driving the study through a Flask test client."""

    def __init__(self, client, query: str = ""):
        self.client = client
        response = client.get("/" + query)
        assert response.status_code == 303, response.data
        self.csrf = csrf_of(client.get("/study").get_data(as_text=True))

    def form(self, path: str, **fields):
        return self.client.post(path, data={"csrf_token": self.csrf, **fields})

    def post_json(self, path: str, body):
        return self.client.post(path, json=body, headers={"X-CSRF-Token": self.csrf})

    def state(self) -> dict:
        return self.client.get("/api/state").get_json()

    def to_comparisons(self):
        assert self.form("/consent", choice="agree").status_code == 303
        assert self.form("/begin").status_code == 303

    def watch(self, token: str, seconds: float | None = None):
        """Show the comparison and report both replays ended, each after its own length
        (or ``seconds``)."""
        for replay, length in enumerate(replay_lengths(self.client.get(
                f"/api/comparisons/{token}").get_json()), start=1):
            response = self.post_json(f"/api/comparisons/{token}/ended", {
                "replay": replay, "watch_seconds": length if seconds is None else seconds})
            assert response.status_code == 200, response.data

    def answer(self, token: str, answer: str):
        return self.post_json(f"/api/comparisons/{token}/answer", {"answer": answer})


def free_port() -> int:
    """A port that was free a moment ago on 127.0.0.1."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class ServerProcess:
    """``quixote serve`` in a subprocess on 127.0.0.1, on a given SQLite file."""

    def __init__(self, folder: Path, replay_dir: Path, database: Path,
                 threads: int | None = None, design: Path | None = None,
                 extra: tuple[str, ...] = ()):
        """``threads=None`` runs the server's default; ``extra``: more ``quixote serve``
        arguments."""
        self.folder, self.replay_dir, self.database = folder, replay_dir, database
        self.threads, self.design, self.extra = threads, design, extra
        self.process = None
        self.port = None

    def start(self) -> ServerProcess:
        env = {**os.environ, "QUIXOTE_SECRET_KEY": SECRET,
               "QUIXOTE_RESEARCHER_TOKEN": TOKEN}
        self.process = subprocess.Popen(
            [sys.executable, "-m", "quixote", "serve", "--port", "0", "--instance",
             str(self.folder / "instance"), "--replays", str(self.replay_dir),
             "--db", f"sqlite:///{self.database}",
             *(["--threads", str(self.threads)] if self.threads else []),
             *(["--config", str(self.design)] if self.design else []), *self.extra],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
            start_new_session=True)  # a group of its own: granian's worker is in it too
        deadline = time.monotonic() + 60
        self.announced = []  # what it printed up to its URLs
        for line in self.process.stdout:
            self.announced.append(line)
            found = re.search(r"participant URL: http://127\.0\.0\.1:(\d+)/", line)
            if found:
                self.port = int(found.group(1))
                break
            if time.monotonic() > deadline:
                break
        if self.port is None:
            self.process.kill()
            raise RuntimeError("the server did not start: " + self.process.stdout.read())
        self._drain = subprocess.Popen(["cat"], stdin=self.process.stdout,
                                       stdout=subprocess.DEVNULL)
        self.process.stdout.close()  # the drain holds its own copy
        return self

    def kill(self, sig=9) -> None:
        """Send ``sig`` to every process of the server (granian's worker with its serving
        process) at once, and wait for the serving one."""
        os.killpg(self.process.pid, sig)
        self.process.wait(timeout=30)
        self._drain.wait(timeout=30)

    def stop(self) -> None:
        if self.process and self.process.poll() is None:
            self.kill(15)


@pytest.fixture
def server_process(tmp_path, replay_dir):
    """Start servers on the test's folder; every one is stopped at the end. Without a
    design, the default study at :data:`FAST_SPEED`; without ``extra``, no per-address
    limit on new sessions (the load tests start hundreds from one address)."""
    started = []

    def start(database: Path | None = None, threads: int = 8,
              design: Path | None = None,
              extra: tuple[str, ...] = ("--sessions-per-address", "0")) -> ServerProcess:
        design = design or write_design(tmp_path, "fast-design.toml", **fast({}))
        server = ServerProcess(tmp_path, replay_dir, database or tmp_path / "study.sqlite3",
                               threads, design, extra).start()
        started.append(server)
        return server

    yield start
    for server in started:
        server.stop()


@pytest.fixture
def without_granian(monkeypatch):
    """granian as if it were not installed, for the test."""
    for name in [m for m in sys.modules if m == "granian" or m.startswith("granian.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "granian", None)


def postgres_tool(name: str) -> str | None:
    """A PostgreSQL server program: on PATH, else where Debian puts it (newest version)."""
    found = shutil.which(name)
    if found:
        return found
    candidates = sorted(Path("/usr/lib/postgresql").glob(f"*/bin/{name}"),
                        key=lambda p: int(p.parts[-3]) if p.parts[-3].isdigit() else 0)
    return str(candidates[-1]) if candidates else None


@pytest.fixture(scope="session")
def postgres_url():
    """A throwaway PostgreSQL on loopback (Debian's postgresql), or a skip saying why."""
    initdb, pg_ctl = postgres_tool("initdb"), postgres_tool("pg_ctl")
    if not (initdb and pg_ctl):
        pytest.skip("PostgreSQL's initdb/pg_ctl are not installed (apt-get install postgresql; "
                    "scripts/test installs it as root)")
    try:
        import psycopg  # noqa: F401
    except ImportError:
        pytest.skip("psycopg is not installed (the project's postgres extra)")
    import tempfile

    folder = Path(tempfile.mkdtemp(prefix="quixote-pg-"))  # pytest's folders are root-only
    data = folder / "data"
    run_as: list[str] = []
    if os.geteuid() == 0:  # PostgreSQL refuses to run as root
        if shutil.which("runuser") is None:
            pytest.skip("running as root without runuser to start PostgreSQL as postgres")
        run_as = ["runuser", "-u", "postgres", "--"]
        shutil.chown(folder, "postgres")
    port = free_port()
    subprocess.run([*run_as, initdb, "-D", str(data), "-A", "trust", "-U", "postgres"],
                   check=True, capture_output=True)
    subprocess.run([*run_as, pg_ctl, "-D", str(data), "-l", str(folder / "log"), "-w", "-o",
                    f"-h 127.0.0.1 -p {port} -k {folder} -c fsync=on", "start"],
                   check=True, capture_output=True)
    try:
        yield f"postgresql+psycopg://postgres@127.0.0.1:{port}/postgres"
    finally:
        subprocess.run([*run_as, pg_ctl, "-D", str(data), "-m", "immediate", "stop"],
                       capture_output=True)
        shutil.rmtree(folder, ignore_errors=True)


def db_snapshot(app) -> dict[str, list[tuple]]:
    """Every row of every table, to show that a refused request changed nothing."""
    from sqlalchemy import select

    from study_server.storage.schema import metadata

    engine = app.extensions["quixote"].engine
    with engine.connect() as connection:
        return {name: sorted(map(tuple, connection.execute(select(table))), key=repr)
                for name, table in metadata.tables.items()}


def db_rows(app, query) -> list:
    """Rows of a Core query on the app's database."""
    engine = app.extensions["quixote"].engine
    with engine.connect() as connection:
        return list(connection.execute(query))


def walk(participant: Participant, answers=("first", "second", "both")) -> list[str]:
    """Answer one comparison per given answer; return the tokens answered."""
    tokens = []
    for answer in answers:
        token = participant.state()["comparison"]
        participant.client.get(f"/api/comparisons/{token}")
        participant.watch(token)
        response = participant.answer(token, answer)
        assert response.status_code == 200, response.data
        tokens.append(token)
    return tokens


@pytest.fixture(scope="session")
def kit():
    """The helpers above, for test modules (test folders are not importable packages)."""
    from types import SimpleNamespace

    return SimpleNamespace(Participant=Participant, snapshot=db_snapshot, rows=db_rows,
                           walk=walk, csrf_of=csrf_of, write_design=write_design,
                           log_in=log_in, log_in_page=log_in_page,
                           kill_under_load=kill_under_load, replay_lengths=replay_lengths,
                           SECRET=SECRET, TOKEN=TOKEN, FAST_SPEED=FAST_SPEED,
                           NO_STEP_FLOOR=NO_STEP_FLOOR,
                           ServerProcess=ServerProcess, HttpParticipant=HttpParticipant)


class NoDelayConnection(http.client.HTTPConnection):
    """http.client sends a POST's headers and body in two writes; without TCP_NODELAY, Nagle
    and delayed ACKs stall each POST by about 40 ms (a browser does not do this)."""

    def connect(self) -> None:
        super().connect()
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)


class HttpParticipant:
    """A scripted participant over real HTTP (one keep-alive connection, its own cookie)."""

    def __init__(self, port: int, pid: str, seed: int = 0):
        import random

        self.connection = NoDelayConnection("127.0.0.1", port, timeout=60)
        self.pid, self.cookie, self.csrf = pid, None, None
        self.rng = random.Random(seed)

    def reconnect(self, port: int) -> None:
        """Talk to another server (a restarted one), keeping the cookie."""
        self.connection.close()
        self.connection = NoDelayConnection("127.0.0.1", port, timeout=60)

    def request(self, method: str, path: str, json_body=None, form=None):
        from urllib.parse import urlencode

        headers = {"Cookie": self.cookie} if self.cookie else {}
        body = None
        if json_body is not None:
            body = json.dumps(json_body)
            headers.update({"Content-Type": "application/json", "X-CSRF-Token": self.csrf})
        elif form is not None:
            body = urlencode({"csrf_token": self.csrf, **form})
            headers["Content-Type"] = "application/x-www-form-urlencoded"
        self.connection.request(method, path, body=body, headers=headers)
        response = self.connection.getresponse()
        data = response.read()
        cookie = response.getheader("Set-Cookie")
        if cookie:
            self.cookie = cookie.split(";")[0]
        return response.status, data

    def start(self) -> None:
        assert self.request("GET", f"/?PROLIFIC_PID={self.pid}")[0] == 303
        status, page = self.request("GET", "/study")
        assert status == 200
        self.csrf = csrf_of(page.decode())

    def state(self) -> dict:
        status, data = self.request("GET", "/api/state")
        assert status == 200, data
        return json.loads(data)

    def run(self, acknowledged: list, retry_last: bool = False) -> None:
        """Consent, begin, and answer every comparison; record each acknowledged answer."""
        self.start()
        assert self.request("POST", "/consent", form={"choice": "agree"})[0] == 303
        assert self.request("POST", "/begin", form={})[0] == 303
        try:
            self.finish(acknowledged, retry_last)
        finally:
            self.connection.close()

    def finish(self, acknowledged: list, retry_last: bool = False) -> None:
        """Answer what is left."""
        mine = []
        while (token := self.state()["comparison"]) is not None:
            status, data = self.request("GET", f"/api/comparisons/{token}")
            assert status == 200, data
            for replay, length in enumerate(replay_lengths(json.loads(data)), start=1):
                status, data = self.request("POST", f"/api/comparisons/{token}/ended",
                                            {"replay": replay, "watch_seconds": length})
                assert status == 200, data
            answer = self.rng.choice(("first", "second", "both"))
            status, data = self.request("POST", f"/api/comparisons/{token}/answer",
                                        {"answer": answer})
            assert status == 200, data
            acknowledged.append((token, answer))
            mine.append((token, answer))
        if retry_last and mine:
            token, answer = mine[-1]
            status, data = self.request("POST", f"/api/comparisons/{token}/answer",
                                        {"answer": answer})
            assert status == 200 and json.loads(data)["repeated"], data


def kill_under_load(server, people, run, acknowledged: list, at_least: int,
                    wait_seconds: float = 90) -> int:
    """Run ``run(person)`` for every person in a thread of its own, kill the server with
    ``kill -9`` once ``acknowledged`` holds ``at_least`` items, wait for the threads;
    return how many were acknowledged at the kill. ``run`` must swallow the errors of a
    dying server (refused or reset connections, cut-off responses)."""
    import threading

    threads = [threading.Thread(target=run, args=(person,)) for person in people]
    for thread in threads:
        thread.start()
    deadline = time.monotonic() + wait_seconds
    while len(acknowledged) < at_least and time.monotonic() < deadline:
        time.sleep(0.005)
    server.kill(9)
    killed_with = len(acknowledged)
    for thread in threads:
        thread.join(timeout=60)
    return killed_with


@pytest.fixture(scope="session")
def http_participant():
    """The class of scripted HTTP participants."""
    return HttpParticipant
