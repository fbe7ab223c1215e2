"""Every bad request is a 4xx with a JSON error that changes nothing; headers and keys."""

from __future__ import annotations

import re
import time
from importlib import resources
from pathlib import Path

import pytest
from flask import request
from sqlalchemy import select

from study_server.app import MAX_BODY_BYTES
from study_server.phases.comparisons.storage import answers


@pytest.fixture
def ready(app, kit):
    """A participant at comparison 1 with both replays ended, and another participant."""
    person = kit.Participant(app.test_client(), "?PROLIFIC_PID=me")
    person.to_comparisons()
    token = person.state()["comparison"]
    person.watch(token)
    other = kit.Participant(app.test_client(), "?PROLIFIC_PID=someone_else")
    other.to_comparisons()
    return person, token, other


def refused(app, kit, send, status: int, message: str) -> None:
    """``send()`` gets ``status`` with a JSON error containing ``message``; nothing changes."""
    before = kit.snapshot(app)
    response = send()
    assert response.status_code == status, response.data
    assert response.is_json and message in response.get_json()["error"], response.data
    assert kit.snapshot(app) == before


def test_bad_answers_and_tokens(app, kit, ready):
    person, token, other = ready
    url = f"/api/comparisons/{token}/answer"
    cases = [
        (lambda: person.post_json(url, {"answer": "quixote"}), 400, "answer 'quixote' is not"),
        (lambda: person.post_json(url, {"answer": 1}), 400, "answer 1 is not valid"),
        (lambda: person.post_json(url, {}), 400, "answer None is not valid"),
        (lambda: person.post_json(url, ["first"]), 400, "must be a JSON object"),
        (lambda: person.client.post(url, data="answer=first", headers={
            "X-CSRF-Token": person.csrf, "Content-Type": "text/plain"}), 400, "JSON object"),
        (lambda: person.answer("no-such-token", "first"), 404, "unknown comparison"),
        (lambda: person.answer("x" * 200, "first"), 400, "is not valid"),
        (lambda: other.answer(token, "first"), 403, "belongs to another participant"),
        (lambda: person.client.post(url, json={"answer": "first"}), 403, "CSRF"),
        (lambda: person.client.post(url, json={"answer": "first"},
                                    headers={"X-CSRF-Token": "forged"}), 403, "CSRF"),
        (lambda: person.post_json(url, {"answer": "first", "pad": "x" * MAX_BODY_BYTES}),
         413, "request body too large; expected at most 16384 bytes"),
        (lambda: app.test_client().post(url, json={"answer": "first"}), 403, "CSRF"),
    ]
    for send, status, message in cases:
        refused(app, kit, send, status, message)


def test_answers_out_of_turn_or_before_the_replays_ended(app, kit, ready):
    person, token, other = ready
    other_token = other.state()["comparison"]
    refused(app, kit, lambda: other.answer(other_token, "first"), 409,
            "both replays must play to the end")
    other.post_json(f"/api/comparisons/{other_token}/ended", {"replay": 2, "watch_seconds": 1})
    refused(app, kit, lambda: other.answer(other_token, "first"), 409, "both replays")
    assert person.answer(token, "first").status_code == 200
    refused(app, kit, lambda: person.answer(token, "second"), 409,
            "a different answer 'second' is refused")


def test_a_retried_answer_is_stored_once(app, kit, ready):
    person, token, _ = ready
    first = person.answer(token, "both")
    retry = person.answer(token, "both")
    assert first.status_code == retry.status_code == 200
    assert (first.get_json()["repeated"], retry.get_json()["repeated"]) == (False, True)
    assert len(kit.rows(app, select(answers))) == 1


def test_a_later_comparison_cannot_be_answered_first(app, kit, ready):
    person, token, _ = ready
    from study_server.phases.comparisons.storage import comparisons

    later = kit.rows(app, select(comparisons.c.token).where(
        comparisons.c.position == 2, comparisons.c.session_id == kit.rows(
            app, select(comparisons.c.session_id).where(comparisons.c.token == token))[0][0]))
    later_token = later[0][0]
    refused(app, kit, lambda: person.client.get(f"/api/comparisons/{later_token}"), 409,
            "comparison 2 is not the current one")  # not shown before its turn
    refused(app, kit, lambda: person.post_json(f"/api/comparisons/{later_token}/ended", {
        "replay": 1, "watch_seconds": 0.01}), 409, "comparison 2 is not the current one")
    refused(app, kit, lambda: person.answer(later_token, "first"), 409, "not the current one")


def test_bad_ended_reports(app, kit, ready):
    person, token, other = ready
    url = f"/api/comparisons/{token}/ended"
    for body, message in [({"replay": 3, "watch_seconds": 1}, "replay 3 is not valid"),
                          ({"replay": True, "watch_seconds": 1}, "replay True is not valid"),
                          ({"replay": 1, "watch_seconds": -1}, "watch_seconds -1"),
                          ({"replay": 1, "watch_seconds": "long"}, "watch_seconds 'long'"),
                          ({"replay": 1.0, "watch_seconds": 0.01}, "replay 1.0 is not valid"),
                          ({"replay": 1, "watch_seconds": 10 ** 400}, "watch_seconds 1000"),
                          ({"replay": 1, "watch_seconds": 1e9}, "watch_seconds 1e+09 is not "
                                                                 "possible")]:
        refused(app, kit, lambda b=body: person.post_json(url, b), 400, message)
    refused(app, kit, lambda: other.post_json(url, {"replay": 1, "watch_seconds": 1}), 403,
            "another participant")


def test_steps_from_the_wrong_state_and_bad_forms(app, kit):
    person = kit.Participant(app.test_client(), "?PROLIFIC_PID=form_tester")
    refused(app, kit, lambda: person.form("/begin"), 409, "not allowed in state 'consent'")
    refused(app, kit, lambda: person.form("/leave"), 409, "not allowed in state 'consent'")
    refused(app, kit, lambda: person.form("/consent", choice="maybe"), 400,
            "choice 'maybe' is not valid")
    refused(app, kit, lambda: person.client.post("/consent", data={"choice": "agree"}), 403,
            "CSRF")
    person.form("/consent", choice="agree")
    refused(app, kit, lambda: person.form("/consent", choice="agree"), 409,
            "not allowed in state 'instructions'")
    refused(app, kit, lambda: app.test_client().post("/begin"), 403, "CSRF")
    refused(app, kit, lambda: app.test_client().get("/api/state"), 400, "no study session")
    refused(app, kit, lambda: app.test_client().get("/?PROLIFIC_PID=<script>"), 400,
            "PROLIFIC_PID '<script>' is not valid")
    refused(app, kit, lambda: person.client.put("/consent"), 405, "not allowed")
    refused(app, kit, lambda: person.client.get("/nowhere"), 404, "not found")


def test_security_headers_and_no_inline_script(app, kit):
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    response = person.client.get("/study")
    csp = response.headers["Content-Security-Policy"]
    assert "script-src 'self'" in csp and "unsafe-inline" not in csp
    assert "default-src 'none'" in csp and "frame-ancestors 'none'" in csp
    assert response.headers["X-Content-Type-Options"] == "nosniff"
    assert response.headers["X-Frame-Options"] == "DENY"
    assert response.headers["Referrer-Policy"] == "no-referrer"
    assert response.headers["Cache-Control"] == "no-store"
    package = Path(resources.files("study_server"))
    templates = sorted([*package.glob("templates/*.html"),
                        *package.glob("phases/*/templates/*/*.html")])  # the study's pages
    assert {"base.html", "consent.html", "page.html", "stories.html"} <= {t.name
                                                                       for t in templates}
    for template in templates:
        text = template.read_text()
        assert not re.search(r"<script(?![^>]*\bsrc=)", text), template.name
        assert not re.search(r"\son[a-z]+=", text), template.name  # no inline handlers
        assert "style=" not in text, template.name


def test_session_cookie_is_http_only_and_same_site(app):
    response = app.test_client().get("/")
    cookie = response.headers["Set-Cookie"]
    assert "HttpOnly" in cookie and "SameSite=Lax" in cookie


def test_secret_key_and_token_are_generated_once_into_the_instance(tmp_path, replay_dir,
                                                                   monkeypatch):
    from study_server import create_app

    monkeypatch.delenv("QUIXOTE_SECRET_KEY", raising=False)
    monkeypatch.delenv("QUIXOTE_RESEARCHER_TOKEN", raising=False)
    config = {"INSTANCE_PATH": tmp_path / "inst", "REPLAYS": str(replay_dir)}
    first = create_app(dict(config))
    second = create_app(dict(config))
    key = (tmp_path / "inst" / "secret_key").read_text().strip()
    assert len(key) >= 40 and first.config["SECRET_KEY"] == second.config["SECRET_KEY"] == key
    assert first.config["RESEARCHER_TOKEN"] == second.config["RESEARCHER_TOKEN"] != key
    assert (tmp_path / "inst" / "secret_key").stat().st_mode & 0o077 == 0
    monkeypatch.setenv("QUIXOTE_SECRET_KEY", "from-the-environment")
    assert create_app(dict(config)).config["SECRET_KEY"] == "from-the-environment"


def test_researcher_pages_need_the_token(app, kit):
    client = app.test_client()
    for path in ("/researcher/", "/researcher/table1.json", "/researcher/answers.csv",
                 "/researcher/answers.json", "/researcher/participants.json"):
        refused(app, kit, lambda p=path: client.get(p), 403, "researcher token required")
        refused(app, kit, lambda p=path: client.get(
            p, headers={"Authorization": "Bearer wrong"}), 403, "researcher token required")
        authorised = client.get(path, headers={"Authorization": f"Bearer {kit.TOKEN}"})
        assert authorised.status_code == 200, path
    refused(app, kit, lambda: client.get("/researcher/answers.xml", headers={
        "Authorization": f"Bearer {kit.TOKEN}"}), 404, "no export 'xml'")
    refused(app, kit, lambda: kit.log_in(client, "nope"), 403, "wrong")
    refused(app, kit, lambda: client.post("/researcher/preview"), 403, "researcher token")
    kit.log_in(client)
    refused(app, kit, lambda: client.post("/researcher/preview"), 403, "CSRF")


def test_the_token_is_refused_in_a_url(app, kit):
    client = app.test_client()
    csrf = kit.csrf_of(client.get("/researcher/login").get_data(as_text=True))
    for send in (lambda: client.get(f"/researcher/login?token={kit.TOKEN}"),
                 lambda: client.get("/researcher/login?token=nope"),
                 lambda: client.post(f"/researcher/login?token={kit.TOKEN}"),
                 lambda: client.post(f"/researcher/login?token={kit.TOKEN}",
                                     data={"token": kit.TOKEN, "csrf_token": csrf})):
        refused(app, kit, send, 400, "not accepted in a URL")
        refused(app, kit, lambda: client.get("/researcher/"), 403, "researcher token required")
    assert kit.log_in(client).status_code == 303  # the form's POST body is the way in
    assert client.get("/researcher/").status_code == 200


def test_a_researcher_login_expires_and_can_be_ended(make_app, kit):
    import time
    from datetime import timedelta

    app = make_app(config={"RESEARCHER_SESSION_LIFETIME": timedelta(hours=1)})
    client = app.test_client()
    assert kit.log_in(client).status_code == 303
    page = client.get("/researcher/").get_data(as_text=True)
    assert 'id="logout"' in page
    response = client.post("/researcher/logout", data={"csrf_token": kit.csrf_of(page)})
    assert response.status_code == 303 and response.headers["Location"] == "/researcher/login"
    refused(app, kit, lambda: client.get("/researcher/"), 403, "researcher token required")
    signer = app.session_interface.get_signing_serializer(app)
    for forged in ({"researcher": True},  # a cookie of the old kind: valid for 30 days
                   {"researcher": True, "researcher_until": time.time() - 1}):
        attacker = app.test_client()
        attacker.set_cookie("study_session", signer.dumps(forged))
        refused(app, kit, lambda a=attacker: a.get("/researcher/"), 403, "researcher token")
    fresh = app.test_client()
    form = fresh.get("/researcher/login")  # no token in the URL: a form to type it into
    assert form.status_code == 200 and 'type="password"' in form.get_data(as_text=True)
    refused(app, kit, lambda: fresh.post("/researcher/login", data={"token": kit.TOKEN}),
            403, "CSRF")
    response = fresh.post("/researcher/login", data={
        "token": kit.TOKEN, "csrf_token": kit.csrf_of(form.get_data(as_text=True))})
    assert response.status_code == 303 and fresh.get("/researcher/").status_code == 200
    until = fresh.get_cookie("study_session")
    assert until is not None and until.expires is None  # ends with the browser, too


def test_the_player_script_is_cached_like_the_other_scripts(app):
    client = app.test_client()
    player = client.get("/assets/player.js")
    study = client.get("/static/comparisons/study.js")
    assert player.status_code == study.status_code == 200
    assert player.headers["Cache-Control"] == study.headers["Cache-Control"] == "no-cache"
    assert "Expires" not in player.headers and "ETag" in player.headers
    again = client.get("/assets/player.js", headers={"If-None-Match": player.headers["ETag"]})
    assert again.status_code == 304
    for response in (player, study, again):
        assert response.headers["X-Content-Type-Options"] == "nosniff"
        response.close()  # a file response stays open until read or closed


def test_a_remembered_session_cookie_is_still_checked(app, kit, monkeypatch):
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    assert person.state()["state"] == "comparing"  # the cookie now remembered as checked
    cookie = person.client.get_cookie("study_session").value
    forged = cookie[:-2] + ("AA" if cookie[-2:] != "AA" else "BB")  # its signature changed
    stranger = app.test_client()
    stranger.set_cookie("study_session", forged)
    assert stranger.get("/api/state").status_code == 400  # no session: open the study link
    copy = app.test_client()
    copy.set_cookie("study_session", cookie)
    assert copy.get("/api/state").get_json()["state"] == "comparing"
    lifetime = app.permanent_session_lifetime.total_seconds()
    now = time.time()
    monkeypatch.setattr(time, "time", lambda: now + lifetime + 5)  # past its lifetime
    assert person.client.get("/api/state").status_code == 400
    monkeypatch.setattr(time, "time", lambda: now - 5)  # signed in the future: refused too
    assert copy.get("/api/state").status_code == 400


def test_a_remembered_session_is_each_requests_own_copy(app, kit):
    person = kit.Participant(app.test_client())
    cookie = person.client.get_cookie("study_session").value
    with app.test_request_context(headers={"Cookie": f"study_session={cookie}"}):
        interface = app.session_interface
        first = interface.open_session(app, request)
        first["csrf_token"] = "changed in one request"
        second = interface.open_session(app, request)
    assert second["csrf_token"] == person.csrf and not second.modified
