"""What the server enforces, tried as an attacker would, against a real ``quixote serve``
process on loopback: playback measured by the server, resuming in a new browser, bodies of
any size, sessions written only at consent, the per-address limit, abandoned sessions,
and the cookie's ``Secure`` flag behind a trusted proxy; under waitress and granian alike."""

from __future__ import annotations

import json
import socket
import sqlite3
import stat
import time
from urllib.parse import urlencode

import pytest

SPEED = 20.0
"""Steps per second of the main server's study: its replays play for up to a few seconds,
long enough to report an end too early, short enough to wait for."""
SECURITY = ("Content-Security-Policy", "X-Content-Type-Options", "X-Frame-Options",
            "Referrer-Policy")


class Browser:
    """One browser: its own cookie and CSRF token, one keep-alive connection."""

    def __init__(self, port: int):
        self.port, self.cookie, self.csrf = port, None, None

    def send(self, method: str, path: str, json_body=None, form=None, headers=None):
        """Status, headers and the decoded body (JSON when it is JSON)."""
        import http.client

        sent = {"Cookie": self.cookie} if self.cookie else {}
        sent.update(headers or {})
        body = None
        if json_body is not None:
            body = json_body if isinstance(json_body, str) else json.dumps(json_body)
            sent.update({"Content-Type": "application/json", "X-CSRF-Token": self.csrf})
        elif form is not None:
            body = urlencode({"csrf_token": self.csrf, **form})
            sent["Content-Type"] = "application/x-www-form-urlencoded"
        connection = http.client.HTTPConnection("127.0.0.1", self.port, timeout=30)
        try:
            connection.request(method, path, body=body, headers=sent)
            response = connection.getresponse()
            data = response.read()
            got = {name.lower(): value for name, value in response.getheaders()}
        finally:
            connection.close()
        if "set-cookie" in got:
            self.cookie = got["set-cookie"].split(";")[0]
        if got.get("content-type", "").startswith("application/json"):
            data = json.loads(data)
        else:
            data = data.decode()
        return response.status, got, data

    def open_link(self, query: str = "") -> int:
        """The study link; the status of the page it leads to."""
        status, _, _ = self.send("GET", "/" + query)
        if status != 303:
            return status
        status, _, page = self.send("GET", "/study")
        if 'name="csrf-token" content="' in page:
            self.csrf = page.split('name="csrf-token" content="')[1].split('"')[0]
        return status

    def to_first_comparison(self, query: str = "") -> str:
        assert self.open_link(query) == 200
        assert self.send("POST", "/consent", form={"choice": "agree"})[0] == 303
        assert self.send("POST", "/begin", form={})[0] == 303
        return self.state()["comparison"]

    def state(self) -> dict:
        status, _, data = self.send("GET", "/api/state")
        assert status == 200, data
        return data

    def ended(self, token: str, replay, seconds):
        return self.send("POST", f"/api/comparisons/{token}/ended",
                         {"replay": replay, "watch_seconds": seconds})

    def answer(self, token: str, answer: str = "both"):
        return self.send("POST", f"/api/comparisons/{token}/answer", {"answer": answer})


def refused(result, status: int, message: str) -> None:
    """A JSON refusal with ``status``, ``message`` in its error, and the security headers."""
    got_status, headers, body = result
    assert got_status == status, (got_status, body)
    assert isinstance(body, dict) and message in body["error"], body
    assert all(name.lower() in headers for name in SECURITY), headers


def rows(database, query: str) -> list[tuple]:
    with sqlite3.connect(database) as connection:
        return connection.execute(query).fetchall()


@pytest.fixture(scope="module", params=("waitress", "granian"))
def study(request, tmp_path_factory, replay_dir, kit):
    """One server for the module, each of the two in turn: the default study at
    :data:`SPEED`, no per-address limit, behind a trusted proxy at 127.0.0.1."""
    folder = tmp_path_factory.mktemp("enforcement")
    design = kit.write_design(folder, stimulus={"playback_speed": SPEED})
    server = kit.ServerProcess(folder, replay_dir, folder / "study.sqlite3", 8, design, (
        "--sessions-per-address", "0", "--trusted-proxy", "127.0.0.1",
        "--server", request.param)).start()
    server.kind = request.param
    yield server
    server.stop()


def test_an_end_is_accepted_only_once_the_server_has_seen_the_replay_play(study, kit):
    person = Browser(study.port)
    token = person.to_first_comparison("?PROLIFIC_PID=player1&STUDY_ID=s&SESSION_ID=a")
    refused(person.ended(token, 1, 0), 409, "it has not been shown yet")  # never fetched
    refused(person.answer(token), 409, "both replays must play to the end")
    _, _, payload = person.send("GET", f"/api/comparisons/{token}")
    shown = time.monotonic()
    lengths = [len(view["steps"]) / SPEED for view in payload["replays"]]
    longest = max((1, 2), key=lambda replay: lengths[replay - 1])
    assert lengths[longest - 1] > 1.0  # the check below needs a replay longer than that
    refused(person.ended(token, longest, 0), 409, "cannot have ended yet")
    refused(person.ended(token, longest, lengths[longest - 1]), 409, "cannot have ended yet")
    for bad, message in [(1.0, "replay 1.0 is not valid"), (True, "replay True is not")]:
        refused(person.ended(token, bad, 1), 400, message)
    huge = '{"replay": 1, "watch_seconds": 1' + "0" * 400 + "}"
    refused(person.send("POST", f"/api/comparisons/{token}/ended", huge), 400,
            "watch_seconds 1000")
    refused(person.answer(token), 409, "both replays must play to the end")
    time.sleep(max(lengths) - (time.monotonic() - shown) + 0.05)
    refused(person.ended(token, 1, 3600), 400, "watch_seconds 3600 is not possible")
    refused(person.ended(token, 2, 0), 400, "watch_seconds 0 is not possible")
    for replay in (1, 2):
        status, _, body = person.ended(token, replay, lengths[replay - 1])
        assert status == 200, body
    assert person.answer(token)[0] == 200
    (measured,) = rows(study.database, "SELECT first_watch_seconds, second_watch_seconds, "
                       f"first_server_seconds, second_server_seconds FROM comparisons "
                       f"WHERE token = '{token}'")
    assert list(measured[:2]) == lengths
    assert all(server >= length - 0.5 for server, length in zip(measured[2:], lengths,
                                                                 strict=True))
    status, _, exported = Browser(study.port).send(
        "GET", "/researcher/answers.json", headers={"Authorization": "Bearer " + kit.TOKEN})
    assert status == 200
    (row,) = [r for r in exported if r["first_watch_seconds"] == lengths[0]
              and r["first_server_seconds"] == measured[2]]
    assert row["second_server_seconds"] == measured[3]


def test_an_end_for_another_comparison_than_the_current_one_is_refused(study):
    person = Browser(study.port)
    person.to_first_comparison()
    database_tokens = rows(study.database, "SELECT token, position FROM comparisons WHERE "
                           "session_id = (SELECT id FROM sessions ORDER BY created_at DESC "
                           "LIMIT 1) ORDER BY position")
    later = database_tokens[1][0]
    refused(person.send("GET", f"/api/comparisons/{later}"), 409,  # not shown before its turn
            "comparison 2 is not the current one")
    refused(person.ended(later, 1, 0.05), 409, "comparison 2 is not the current one")
    refused(person.answer(later), 409, "not the current one")


def test_a_prolific_pid_alone_does_not_open_its_session_in_a_new_browser(study):
    owner = Browser(study.port)
    link = "?PROLIFIC_PID=victim1&STUDY_ID=st9&SESSION_ID=se9"
    token = owner.to_first_comparison(link)
    for partial in ("?PROLIFIC_PID=victim1", "?PROLIFIC_PID=victim1&STUDY_ID=st9",
                    "?PROLIFIC_PID=victim1&STUDY_ID=st9&SESSION_ID=guess"):
        thief = Browser(study.port)
        assert thief.open_link(partial) == 200  # an attempt of its own, at consent
        assert (thief.state()["state"], thief.state()["comparison"]) == ("consent", None)
        refused(thief.send("GET", f"/api/comparisons/{token}"), 400, "no study session")
    again = Browser(study.port)  # the participant's own new browser, the same attempt
    assert again.open_link(link) == 200
    assert again.state()["comparison"] == token


def test_a_squatter_who_consents_first_does_not_lock_out_the_real_link(study):
    squatter = Browser(study.port)
    squatter.to_first_comparison("?PROLIFIC_PID=victim2&STUDY_ID=st9&SESSION_ID=made-up")
    owner = Browser(study.port)
    token = owner.to_first_comparison("?PROLIFIC_PID=victim2&STUDY_ID=st9&SESSION_ID=real")
    assert token is not None and owner.state()["state"] == "comparing"
    people = rows(study.database, "SELECT participant, prolific_session_id FROM sessions "
                                  "WHERE prolific_session_id IN ('made-up', 'real')")
    assert len(people) == 2 and len({participant for participant, _ in people}) == 2


def test_a_researcher_cookie_copied_before_logout_is_refused_after_it(study, kit):
    refused(Browser(study.port).send("GET", f"/researcher/login?token={kit.TOKEN}"), 400,
            "not accepted in a URL")
    researcher = Browser(study.port)
    researcher.csrf = kit.csrf_of(researcher.send("GET", "/researcher/login")[2])
    assert researcher.send("POST", "/researcher/login", form={"token": kit.TOKEN})[0] == 303
    status, _, overview = researcher.send("GET", "/researcher/")
    assert status == 200
    thief = Browser(study.port)
    thief.cookie = researcher.cookie  # copied while the researcher is logged in
    exports = ("/researcher/", "/researcher/answers.csv", "/researcher/answers.json")
    assert [thief.send("GET", path)[0] for path in exports] == [200] * len(exports)
    researcher.csrf = kit.csrf_of(overview)
    assert researcher.send("POST", "/researcher/logout", form={})[0] == 303
    for path in exports:
        refused(thief.send("GET", path), 403, "researcher token required")


def test_oversized_and_malformed_requests_get_the_json_error_with_security_headers(study):
    person = Browser(study.port)
    token = person.to_first_comparison()
    for size in (20_000, 70_000):  # over the application's cap; over the old server's
        body = json.dumps({"answer": "both", "pad": "x" * size})
        refused(person.send("POST", f"/api/comparisons/{token}/answer", body), 413,
                "too large")
    # Over waitress's own limit a body is refused from the headers alone (by waitress, or by
    # the application under granian), and a request that is not HTTP at all: in the same
    # JSON form, except granian's own refusal of the latter (a 400 with an empty body).
    from study_server.serving.waitress_serve import SERVER_BODY_LIMIT

    over = str(SERVER_BODY_LIMIT + 1).encode()
    for request, status in [(f"POST /api/comparisons/{token}/answer HTTP/1.1\r\nHost: a\r\n"
                             "Content-Type: application/json\r\nContent-Length: ".encode()
                             + over + b"\r\n\r\n", b"413"),
                            (b"GARBAGE\r\n\r\n", b"400")]:
        with socket.create_connection(("127.0.0.1", study.port), timeout=10) as raw:
            raw.sendall(request)
            reply = b""
            while chunk := raw.recv(65536):
                reply += chunk
        head, _, body = reply.partition(b"\r\n\r\n")
        assert head.split(b" ")[1] == status, head
        if study.kind == "granian" and status == b"400":
            assert body == b"" and b"content-length: 0" in head.lower(), reply
            continue
        assert b"application/json" in head.lower(), head
        assert b"content-security-policy" in head.lower(), head
        assert json.loads(body)["status"] == int(status)


def test_opening_the_link_writes_nothing_until_consent(study):
    before = rows(study.database, "SELECT count(*) FROM sessions")[0][0]
    for method in ("GET", "HEAD", "GET"):
        Browser(study.port).send(method, "/?PROLIFIC_PID=bot" + method)
        Browser(study.port).send(method, "/")
    assert rows(study.database, "SELECT count(*) FROM sessions")[0][0] == before
    person = Browser(study.port)
    assert person.open_link("?PROLIFIC_PID=joiner") == 200
    assert person.state()["state"] == "consent"
    assert person.send("POST", "/consent", form={"choice": "agree"})[0] == 303
    assert rows(study.database, "SELECT count(*) FROM sessions")[0][0] == before + 1
    assert person.state()["state"] == "instructions"


def test_the_database_file_is_private(study):
    for suffix in ("", "-wal", "-shm"):
        path = study.database.with_name(study.database.name + suffix)
        assert stat.S_IMODE(path.stat().st_mode) & 0o077 == 0, (path, oct(path.stat().st_mode))


def test_the_cookie_is_secure_behind_a_trusted_https_proxy(study):
    status, headers, _ = Browser(study.port).send("GET", "/", headers={
        "X-Forwarded-Proto": "https"})
    assert status == 303 and "; Secure" in headers["set-cookie"]
    _, plain, _ = Browser(study.port).send("GET", "/")
    assert "Secure" not in plain["set-cookie"]


def test_bots_are_limited_per_address_and_abandoned_sessions_give_their_slots_back(
        tmp_path, server_process, kit):
    design = kit.write_design(tmp_path, study={"abandon_after_minutes": 0.02},
                              stimulus={"playback_speed": kit.FAST_SPEED})
    server = server_process(design=design, extra=("--sessions-per-address", "3"))
    bot = Browser(server.port)
    token = bot.to_first_comparison()
    time.sleep(1.5)  # longer than abandon_after_minutes
    newcomer = Browser(server.port)
    newcomer.to_first_comparison()  # assigning its pairs expires the idle bot
    assert bot.state()["state"] == "abandoned" and bot.state()["code"] == "PHARMACY-EARLY"
    refused(bot.answer(token), 409, "not allowed in state 'abandoned'")
    states = dict(rows(server.database, "SELECT state, count(*) FROM sessions GROUP BY state"))
    assert states == {"abandoned": 1, "comparing": 1}
    third = Browser(server.port)
    assert third.open_link() == 200
    assert third.send("POST", "/consent", form={"choice": "decline"})[0] == 303
    fourth = Browser(server.port)
    assert fourth.open_link("?PROLIFIC_PID=one_more") == 200
    refused(fourth.send("POST", "/consent", form={"choice": "agree"}), 429,
            "too many new sessions from this address (3 in the last 60 minutes; at most 3)")
    # without --trusted-proxy, X-Forwarded-Proto is not believed (nor -For, for the limit)
    _, headers, _ = Browser(server.port).send("GET", "/", headers={
        "X-Forwarded-Proto": "https"})
    assert "Secure" not in headers["set-cookie"]


def _consent(port: int, forwarded: dict[str, str]):
    """A new participant's consent, sent with ``forwarded`` headers: the response."""
    person = Browser(port)
    assert person.open_link() == 200
    return person.send("POST", "/consent", form={"choice": "agree"}, headers=forwarded)


@pytest.mark.parametrize("server_kind", ("waitress", "granian"))
def test_either_server_believes_the_trusted_proxy_s_headers_and_no_one_else_s(
        tmp_path, server_process, server_kind):
    """The scheme and the participant's address come from the trusted proxy alone, under
    waitress and granian alike; one new session an address."""
    limit = ("--sessions-per-address", "1", "--server", server_kind)
    behind = server_process(tmp_path / "behind.sqlite3",
                            extra=(*limit, "--trusted-proxy", "127.0.0.1"))
    status, headers, _ = Browser(behind.port).send("GET", "/", headers={
        "X-Forwarded-Proto": "https"})
    assert status == 303 and "; Secure" in headers["set-cookie"]
    assert _consent(behind.port, {"X-Forwarded-For": "203.0.113.1"})[0] == 303
    assert _consent(behind.port, {"X-Forwarded-For": "203.0.113.2"})[0] == 303
    refused(_consent(behind.port, {"X-Forwarded-For": "198.51.100.9, 203.0.113.1"}), 429,
            "too many new sessions from this address")  # the proxy's own hop is the last
    assert rows(behind.database, "SELECT count(*) FROM sessions") == [(2,)]

    elsewhere = server_process(tmp_path / "elsewhere.sqlite3",
                               extra=(*limit, "--trusted-proxy", "192.0.2.7"))
    _, headers, _ = Browser(elsewhere.port).send("GET", "/", headers={
        "X-Forwarded-Proto": "https"})
    assert "Secure" not in headers["set-cookie"]
    assert _consent(elsewhere.port, {"X-Forwarded-For": "203.0.113.1"})[0] == 303
    refused(_consent(elsewhere.port, {"X-Forwarded-For": "203.0.113.2"}), 429,
            "too many new sessions from this address")  # both are 127.0.0.1 to it
