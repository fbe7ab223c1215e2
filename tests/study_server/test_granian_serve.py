"""``quixote serve --server granian``: the study served by granian's worker process, on a
real server on loopback (the kill -9 test of the play phase runs on it too:
test_play_process.py)."""

from __future__ import annotations

import http.client
import json
import os
import re
import subprocess
import sys
import time

import pytest

from quixote.cli import main
from study_server.app import MAX_BODY_BYTES
from study_server.routes.security import SECURITY_HEADERS
from study_server.serving.granian_serve import serve_granian


@pytest.fixture
def granian_server(tmp_path, server_process, kit):
    design = kit.write_design(tmp_path, study={"phases": ["play"]}, play=kit.NO_STEP_FLOOR)
    return server_process(tmp_path / "study.sqlite3", design=design,
                          extra=("--sessions-per-address", "0", "--server", "granian"))


def _get(port: int, method: str, path: str, body: bytes | None = None,
         headers: dict | None = None):
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    try:
        connection.request(method, path, body=body, headers=headers or {})
        response = connection.getresponse()
        return response.status, dict(response.getheaders()), response.read()
    finally:
        connection.close()


def test_the_application_answers_with_its_headers_and_its_json_refusals(granian_server):
    status, headers, body = _get(granian_server.port, "GET", "/healthz")
    assert status == 200, body
    assert headers.get("server") == "granian"
    lowered = {k.lower(): v for k, v in headers.items()}
    for name, value in SECURITY_HEADERS.items():
        assert lowered[name.lower()] == value, name
    status, _, body = _get(granian_server.port, "POST", "/api/plays/x/steps",
                           b"{" + b" " * (MAX_BODY_BYTES + 1) + b"}",
                           {"Content-Type": "application/json"})
    assert status == 413
    assert json.loads(body)["status"] == 413


def test_a_person_plays_through_granian(granian_server, http_participant):
    person = http_participant(granian_server.port, "granian-player")
    person.start()
    assert person.request("POST", "/consent", form={"choice": "agree"})[0] == 303
    assert person.request("POST", "/begin", form={})[0] == 303
    status, data = person.request("GET", "/api/play")
    assert status == 200, data
    play_id = json.loads(data)["play"]
    status, data = person.request("POST", f"/api/plays/{play_id}/steps",
                                  {"step": 1, "action": "Go outside"})
    assert status == 200, data
    assert json.loads(data)["action"] == "Go outside House"
    status, data = person.request("POST", f"/api/plays/{play_id}/steps",
                                  {"step": 1, "action": "Move east"})
    assert status == 409, data  # the stored step 1 was another action
    person.connection.close()


def test_the_worker_ends_when_the_serving_process_is_killed(tmp_path, kit, replay_dir):
    design = kit.write_design(tmp_path, study={"phases": ["play"]}, play=kit.NO_STEP_FLOOR)
    process = subprocess.Popen(
        [sys.executable, "-m", "quixote", "serve", "--server", "granian", "--port", "0",
         "--instance", str(tmp_path / "instance"), "--replays", str(replay_dir), "--config",
         str(design)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True)
    worker = None
    try:
        deadline = time.monotonic() + 60
        for line in process.stdout:
            found = re.search(r"worker-1 with PID: (\d+)", line)
            if found:
                worker = int(found.group(1))
            if "participant URL" in line:  # the worker serves
                break
            assert time.monotonic() < deadline, "granian's worker did not start"
        assert worker is not None and _alive(worker)
        process.kill()  # the serving process only, as kill -9 would
        process.wait(timeout=30)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and _alive(worker):
            time.sleep(0.1)
        assert not _alive(worker), "the worker went on serving without its serving process"
    finally:
        if process.poll() is None:
            os.killpg(process.pid, 9)
            process.wait(timeout=30)
        if worker is not None and _alive(worker):
            os.kill(worker, 9)
        process.stdout.close()


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_without_the_extra_the_command_says_so_and_writes_nothing(tmp_path, capsys,
                                                                  without_granian):
    assert main(["serve", "--server", "granian", "--port", "0",
                 "--instance", str(tmp_path / "instance")]) == 2
    assert "--server granian needs the granian extra" in capsys.readouterr().err
    assert not (tmp_path / "instance").exists()


@pytest.mark.parametrize(("port", "threads", "message"), (
    (70000, 8, "port 70000 is not valid"),
    (0, 0, "threads 0 is not valid"),
    (0, True, "threads True is not valid"),
))
def test_bad_settings_are_refused_before_anything_starts(port, threads, message):
    with pytest.raises(ValueError, match=message):
        serve_granian({}, "127.0.0.1", port, threads)


@pytest.mark.parametrize(("trusted", "peer", "believed"), (
    ("10.0.0.5", "10.0.0.5", True),
    ("10.0.0.5", "10.0.0.6", False),
    (None, "10.0.0.5", False),
))
def test_forwarding_headers_reach_the_application_only_from_the_trusted_proxy(
        trusted, peer, believed):
    from flask import Flask, jsonify, request

    from study_server.serving.granian_serve import believe_proxy

    app = Flask("echo")

    @app.get("/")
    def echo():
        return jsonify(scheme=request.scheme, address=request.remote_addr,
                       forwarded=sorted(k for k, _ in request.headers.items()
                                        if "forward" in k.lower()))

    believe_proxy(app, trusted)
    got = app.test_client().get("/", environ_base={"REMOTE_ADDR": peer}, headers={
        "X-Forwarded-Proto": "https", "X-Forwarded-For": "198.51.100.1, 203.0.113.7",
        "X-Forwarded-Host": "evil.example", "Forwarded": "for=192.0.2.1"}).get_json()
    if believed:
        assert got["scheme"] == "https" and got["address"] == "203.0.113.7"
        assert "X-Forwarded-Host" not in got["forwarded"] and "Forwarded" not in got["forwarded"]
    else:
        assert got == {"scheme": "http", "address": peer, "forwarded": []}
