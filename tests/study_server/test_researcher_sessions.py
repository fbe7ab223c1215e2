"""The researcher's logins are sessions kept on the server: logout, expiry and a change of
token end them for every copy of the cookie; the database keeps only hashes."""

from __future__ import annotations

import hashlib
import time
from datetime import datetime, timedelta

import pytest
from sqlalchemy import select, update

from study_server import create_app
from study_server.services.researcher_sessions import ResearcherSessions
from study_server.storage.tables import researcher_sessions

RESEARCHER_PATHS = ("/researcher/", "/researcher/answers.csv", "/researcher/answers.json",
                    "/researcher/participants.json", "/researcher/table1.json")


def copy_of(app, client):
    """Another browser holding a copy of ``client``'s cookie, as a thief would."""
    thief = app.test_client()
    thief.set_cookie("study_session", client.get_cookie("study_session").value)
    return thief


def cookie_session_id(app, client) -> str:
    """The researcher's session id that ``client``'s signed cookie carries."""
    signer = app.session_interface.get_signing_serializer(app)
    return signer.loads(client.get_cookie("study_session").value)["researcher_session"]


def assert_refused(client, paths=RESEARCHER_PATHS) -> None:
    for path in paths:
        response = client.get(path)
        assert response.status_code == 403, (path, response.data)
        assert "researcher token required" in response.get_json()["error"], path


def assert_open(client, paths=RESEARCHER_PATHS) -> None:
    for path in paths:
        assert client.get(path).status_code == 200, path


def test_a_cookie_copied_before_logout_is_refused_after_it(app, kit):
    researcher = app.test_client()
    assert kit.log_in(researcher).status_code == 303
    thief = copy_of(app, researcher)
    assert_open(thief)  # the copy works while the session is open
    page = researcher.get("/researcher/").get_data(as_text=True)
    response = researcher.post("/researcher/logout", data={"csrf_token": kit.csrf_of(page)})
    assert response.status_code == 303
    assert_refused(thief)
    assert_refused(researcher)
    assert kit.rows(app, select(researcher_sessions)) == []


def test_logout_ends_only_its_own_session(app, kit):
    first, second = app.test_client(), app.test_client()
    kit.log_in(first)
    kit.log_in(second)
    page = first.get("/researcher/").get_data(as_text=True)
    first.post("/researcher/logout", data={"csrf_token": kit.csrf_of(page)})
    assert_refused(first, ("/researcher/",))
    assert_open(second, ("/researcher/",))
    assert len(kit.rows(app, select(researcher_sessions))) == 1


def test_the_database_keeps_a_hash_of_the_session_id_and_a_fingerprint_of_the_token(
        app, kit):
    researcher = app.test_client()
    kit.log_in(researcher)
    session_id = cookie_session_id(app, researcher)
    assert len(session_id) >= 40  # 32 random bytes
    [row] = kit.rows(app, select(researcher_sessions))
    assert row.id_sha256 == hashlib.sha256(session_id.encode()).hexdigest()
    stored = " ".join(map(str, row))
    assert session_id not in stored and kit.TOKEN not in stored
    # The fingerprint is keyed: the token's plain hash is not it.
    assert row.token_fingerprint != hashlib.sha256(kit.TOKEN.encode()).hexdigest()
    # A cookie naming the stored hash (someone who read the table) opens nothing.
    signer = app.session_interface.get_signing_serializer(app)
    reader = app.test_client()
    reader.set_cookie("study_session", signer.dumps({"researcher_session": row.id_sha256}))
    assert_refused(reader, ("/researcher/",))


def test_a_login_expires_on_the_servers_clock(make_app, kit):
    app = make_app(config={"RESEARCHER_SESSION_LIFETIME": timedelta(seconds=1)})
    researcher = app.test_client()
    kit.log_in(researcher)
    [row] = kit.rows(app, select(researcher_sessions))
    lasts = datetime.fromisoformat(row.expires_at) - datetime.fromisoformat(row.created_at)
    assert abs(lasts - timedelta(seconds=1)) < timedelta(seconds=0.1)
    cookie = researcher.get_cookie("study_session").value
    assert_open(researcher, ("/researcher/",))
    time.sleep(1.2)
    assert researcher.get_cookie("study_session").value == cookie  # the cookie is unchanged
    assert_refused(researcher)


def test_an_expiry_written_on_the_server_is_what_counts(app, kit):
    researcher = app.test_client()
    kit.log_in(researcher)
    with app.extensions["quixote"].engine.begin() as connection:
        connection.execute(update(researcher_sessions).values(
            expires_at="2000-01-01T00:00:00.000000Z"))
    assert_refused(researcher)
    kit.log_in(app.test_client())  # the next login deletes the expired session
    assert len(kit.rows(app, select(researcher_sessions))) == 1


def test_a_changed_token_revokes_every_session(make_app, kit, tmp_path, replay_dir):
    app = make_app()
    researchers = [app.test_client() for _ in range(2)]
    for researcher in researchers:
        kit.log_in(researcher)
    cookies = [r.get_cookie("study_session").value for r in researchers]
    # The server started again on the same study with another token (the same secret key,
    # so the old cookies' signatures still hold).
    restarted = create_app({"DESIGN": app.extensions["quixote"].design,
                            "INSTANCE_PATH": tmp_path / "instance", "REPLAYS": str(replay_dir),
                            "SECRET_KEY": kit.SECRET, "RESEARCHER_TOKEN": "a-new-token",
                            "TESTING": True})
    try:
        for cookie in cookies:
            replayed = restarted.test_client()
            replayed.set_cookie("study_session", cookie)
            assert_refused(replayed)
        bearer = restarted.test_client().get(
            "/researcher/", headers={"Authorization": f"Bearer {kit.TOKEN}"})
        assert bearer.status_code == 403
        fresh = restarted.test_client()
        assert kit.log_in(fresh, "a-new-token").status_code == 303
        assert_open(fresh, ("/researcher/",))
        # The revoked sessions are deleted by that login: only the new one is left.
        assert len(kit.rows(restarted, select(researcher_sessions))) == 1
    finally:
        restarted.extensions["quixote"].engine.dispose()


def test_bearer_requests_open_no_session(app, kit):
    client = app.test_client()
    response = client.get("/researcher/answers.csv",
                          headers={"Authorization": f"Bearer {kit.TOKEN}"})
    assert response.status_code == 200
    assert kit.rows(app, select(researcher_sessions)) == []
    assert_refused(client, ("/researcher/",))  # nothing remembered for the next request


@pytest.mark.parametrize("lifetime", [timedelta(0), timedelta(seconds=-5), 3600, None])
def test_a_bad_lifetime_is_refused_naming_the_setting(app, lifetime):
    engine = app.extensions["quixote"].engine
    with pytest.raises(ValueError, match="RESEARCHER_SESSION_LIFETIME .* is not valid"):
        ResearcherSessions(engine, b"key", lifetime)
