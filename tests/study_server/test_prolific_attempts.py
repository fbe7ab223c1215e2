"""Prolific attempts: a session is keyed by PROLIFIC_PID, STUDY_ID and SESSION_ID, so a
squatter who knows someone's PROLIFIC_PID never blocks their real link; every attempt is
its own participant in the exports and is shown to the researcher, flagged."""

from __future__ import annotations

import csv
import hashlib
import hmac
import io
import json
import threading

import pytest
from sqlalchemy import inspect, select

from analysis.loading import load_answers, load_answers_from_db
from quixote.cli import main
from replays.human_plays import load_plays
from study_server import create_app
from study_server.services.joining import join
from study_server.storage.db import create_study_engine, read_transaction, write_transaction
from study_server.storage.schema import SCHEMA_VERSION, init_db, metadata
from study_server.storage.tables import schema_version, sessions

VICTIM = "?PROLIFIC_PID=victim01&STUDY_ID=study9&SESSION_ID=real-attempt"
SQUATTER = "?PROLIFIC_PID=victim01&STUDY_ID=study9&SESSION_ID=made-up"


def pseudonym(kit, value: str) -> str:
    return hmac.new(kit.SECRET.encode(), f"prolific:{value}".encode(),
                    hashlib.sha256).hexdigest()


def squatted(app, kit):
    """The squatter consents first and answers one comparison; then the owner, from the
    real link, walks the whole study. Both participants."""
    squatter = kit.Participant(app.test_client(), SQUATTER)
    squatter.to_comparisons()
    kit.walk(squatter, ("first",))
    owner = kit.Participant(app.test_client(), VICTIM)
    assert owner.state()["state"] == "consent"
    owner.to_comparisons()
    kit.walk(owner, ("first", "second", "both"))
    return squatter, owner


def test_a_squatter_with_someones_prolific_pid_does_not_block_their_real_link(app, kit):
    squatter, owner = squatted(app, kit)
    design = app.extensions["quixote"].design
    state = owner.state()
    assert (state["state"], state["code"]) == ("completed", design.completion_code)
    assert squatter.state()["answered"] == 1
    # A new browser of each attempt returns to that attempt's session, and to no other.
    again = kit.Participant(app.test_client(), VICTIM)
    assert again.state()["state"] == "completed"
    theirs = kit.Participant(app.test_client(), SQUATTER)
    assert (theirs.state()["state"], theirs.state()["answered"]) == ("comparing", 1)
    rows = kit.rows(app, select(sessions.c.participant, sessions.c.prolific_key,
                                sessions.c.prolific_session_id))
    assert len(rows) == 2 and len({row.participant for row in rows}) == 2
    assert {row.prolific_key for row in rows} == {pseudonym(kit, "victim01")}


def test_two_browsers_of_one_attempt_share_its_session(app, kit):
    first = kit.Participant(app.test_client(), VICTIM)
    second = kit.Participant(app.test_client(), VICTIM)  # both visitors, neither consented
    first.form("/consent", choice="agree")
    second.form("/consent", choice="agree")
    assert len(kit.rows(app, select(sessions))) == 1
    first.form("/begin")
    assert first.state()["comparison"] == second.state()["comparison"] is not None


def test_every_attempt_is_listed_and_flagged_for_the_researcher(app, kit):
    squatted(app, kit)
    single = kit.Participant(app.test_client(), "?PROLIFIC_PID=alone01&STUDY_ID=study9"
                                                "&SESSION_ID=s1")
    single.to_comparisons()
    kit.walk(single, ("both",))
    anonymous = kit.Participant(app.test_client())
    anonymous.to_comparisons()
    researcher = app.test_client()
    kit.log_in(researcher)
    people = researcher.get("/researcher/participants.json").get_json()["participants"]
    attempts = [p for p in people if p["prolific_pseudonym"] == pseudonym(kit, "victim01")]
    assert [(p["attempt"], p["prolific_attempts"], p["repeated_prolific_id"],
             p["prolific_session_id"], p["study_id"]) for p in attempts] == [
        (1, 2, True, "made-up", "study9"), (2, 2, True, "real-attempt", "study9")]
    assert attempts[0]["participant"] == pseudonym(kit, "victim01")  # as before attempts
    assert attempts[1]["participant"] != attempts[0]["participant"]
    others = {p["prolific_session_id"]: p for p in people if p not in attempts}
    assert (others["s1"]["prolific_attempts"], others["s1"]["repeated_prolific_id"]) == (
        1, False)
    assert (others[None]["prolific_attempts"], others[None]["repeated_prolific_id"]) == (
        None, False)
    page = researcher.get("/researcher/").get_data(as_text=True)
    assert 'id="repeated-prolific-ids">2 sessions share a' in page
    assert page.count('class="repeated"') == 2
    assert "<strong>attempt 1 of 2</strong>" in page and "<strong>attempt 2 of 2</strong>" in page
    assert page.count("the only one") == 1  # the single attempt; none without PROLIFIC_PID
    assert "<code>real-attempt</code>" in page and "<code>made-up</code>" in page


def test_the_answers_export_flags_the_attempts_and_the_analysis_reads_it(app, kit,
                                                                          tmp_path):
    squatter, owner = squatted(app, kit)
    researcher = app.test_client()
    kit.log_in(researcher)
    text = researcher.get("/researcher/answers.csv").get_data(as_text=True)
    records = list(csv.DictReader(io.StringIO(text)))
    assert len(records) == 4 and {r["prolific_attempts"] for r in records} == {"2"}
    by_session = {}
    for record in records:
        by_session.setdefault(record["session_id"], set()).add(record["participant"])
    assert sorted(len(found) for found in by_session.values()) == [1, 1]  # one each
    assert len(set().union(*by_session.values())) == 2  # two participants, never merged
    path = tmp_path / "answers.csv"
    path.write_text(text)
    loaded = load_answers(path)  # no "answered condition twice": each attempt its own
    assert list(loaded["prolific_attempts"]) == [2] * 4
    from_db = load_answers_from_db(str(app.extensions["quixote"].engine.url))
    assert sorted(from_db["answer_id"]) == sorted(loaded["answer_id"])
    table = researcher.get("/researcher/table1.json").get_json()["counts"]
    assert sum(n for row in table.values() for n in row.values()) == 4


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request, tmp_path):
    """An empty study database of each kind (PostgreSQL: a database of its own)."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'attempts.sqlite3'}"
        return
    server = request.getfixturevalue("postgres_url")
    admin = create_study_engine(server).execution_options(isolation_level="AUTOCOMMIT")
    with admin.connect() as connection:
        connection.exec_driver_sql("DROP DATABASE IF EXISTS quixote_attempts")
        connection.exec_driver_sql("CREATE DATABASE quixote_attempts")
    admin.dispose()
    yield server.rsplit("/", 1)[0] + "/quixote_attempts"


def test_attempts_joining_at_once_get_one_session_each(database_url, tmp_path, replay_dir,
                                                       kit):
    """Three servers on one database (each its own engine and group commit): on PostgreSQL
    their transactions overlap, and the unique constraints decide."""
    servers = [create_app({"DATABASE_URL": database_url, "INSTANCE_PATH": tmp_path / "i",
                           "REPLAYS": str(replay_dir), "SECRET_KEY": kit.SECRET,
                           "RESEARCHER_TOKEN": kit.TOKEN, "NEW_SESSIONS_PER_ADDRESS": 0})
               for _ in range(3)]
    journeys = [server.extensions["quixote"] for server in servers]
    key = journeys[0].pseudonym("prolific", "crowded")
    visitors = [{"pid": key, "study": "st", "session": f"attempt{n}"} for n in range(6)]
    visitors += [{"pid": key, "study": "st", "session": "attempt0"}] * 3  # the same again
    start, joined, errors = threading.Barrier(len(visitors)), [], []

    def run(journey, visitor) -> None:
        start.wait()
        try:
            joined.append((visitor["session"], join(journey, visitor, True, None)))
        except Exception as error:  # reported below, with the others
            errors.append(error)

    threads = [threading.Thread(target=run, args=(journeys[n % 3], visitor))
               for n, visitor in enumerate(visitors)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=60)
    try:
        assert errors == []
        assert len({sid for name, sid in joined if name == "attempt0"}) == 1
        assert len({sid for _, sid in joined}) == 6
        with read_transaction(journeys[0].engine) as connection:
            rows = connection.execute(select(sessions.c.participant)).all()
        assert len(rows) == len({row.participant for row in rows}) == 6
    finally:
        for journey in journeys:
            journey.engine.dispose()


VERSION_6_SESSIONS = """CREATE TABLE sessions (
    id VARCHAR(32) NOT NULL, participant VARCHAR(64) NOT NULL, prolific_key VARCHAR(64),
    study_id VARCHAR(64), prolific_session_id VARCHAR(64), preview BOOLEAN NOT NULL,
    state VARCHAR(16) NOT NULL, created_at VARCHAR(32) NOT NULL,
    updated_at VARCHAR(32) NOT NULL, consent_version VARCHAR(64),
    design_sha256 VARCHAR(64) NOT NULL, address_key VARCHAR(64),
    PRIMARY KEY (id), UNIQUE (prolific_key))"""
"""The sessions table as schema version 6 made it: one session per PROLIFIC_PID."""


def version_6_database(url: str):
    """A study database of schema version 6, with two sessions and a comparison."""
    engine = create_study_engine(url)
    with write_transaction(engine) as connection:
        connection.exec_driver_sql(VERSION_6_SESSIONS)
        connection.exec_driver_sql("CREATE INDEX ix_sessions_updated_at ON sessions "
                                   "(updated_at)")
        connection.exec_driver_sql("CREATE INDEX ix_sessions_address_created ON sessions "
                                   "(address_key, created_at)")
        metadata.create_all(connection)  # every other table, referring to that one
        connection.execute(schema_version.insert(), [
            {"version": v, "applied_at": "2026-01-01T00:00:00.000000Z"} for v in range(1, 7)])
        for sid, key in (("s1", "k1"), ("s2", None)):
            connection.execute(sessions.insert().values(
                id=sid, participant=f"p-{sid}", prolific_key=key, study_id="st",
                prolific_session_id="a", preview=False, state="comparing",
                created_at=f"2026-01-0{sid[1]}T00:00:00.000000Z",
                updated_at="2026-01-01T00:00:00.000000Z", design_sha256="d" * 64))
        connection.exec_driver_sql(
            "INSERT INTO comparisons (token, session_id, position, condition, other_agent, "
            "quixote_position, first_sha256, second_sha256) VALUES "
            "('t1', 's1', 1, 'C1', 'human', 1, 'x', 'y')")
    return engine


def test_a_version_6_database_gets_one_session_per_attempt(database_url):
    engine = version_6_database(database_url)
    try:
        assert init_db(engine) == init_db(engine) == SCHEMA_VERSION
        with read_transaction(engine) as connection:
            found = inspect(connection)
            unique = {u["name"]: u["column_names"]
                      for u in found.get_unique_constraints("sessions")}
            assert unique == {"uq_sessions_participant": ["participant"],
                              "uq_sessions_prolific_attempt": [
                                  "prolific_key", "study_id", "prolific_session_id"]}
            indexes = {index["name"] for index in found.get_indexes("sessions")}
            assert {"ix_sessions_updated_at", "ix_sessions_address_created"} <= indexes
            referred = {fk["referred_table"] for fk in found.get_foreign_keys("comparisons")}
            assert referred == {"sessions"}
            kept = connection.execute(select(sessions.c.id, sessions.c.prolific_key)
                                      .order_by(sessions.c.id)).all()
            assert [tuple(row) for row in kept] == [("s1", "k1"), ("s2", None)]
            if connection.dialect.name == "sqlite":
                assert connection.exec_driver_sql("PRAGMA foreign_key_check").all() == []
            connection.exec_driver_sql("SELECT * FROM answers_export").all()
        with write_transaction(engine) as connection:  # a second attempt of k1 is allowed
            connection.execute(sessions.insert().values(
                id="s3", participant="p-s3", prolific_key="k1", study_id="st",
                prolific_session_id="b", preview=False, state="consent",
                created_at="2026-01-03T00:00:00.000000Z",
                updated_at="2026-01-03T00:00:00.000000Z", design_sha256="d" * 64))
    finally:
        engine.dispose()


PEOPLE = (VICTIM, SQUATTER, "?PROLIFIC_PID=alone01&STUDY_ID=study9&SESSION_ID=s1", "")
"""Two attempts of one Prolific ID, a Prolific ID with one, and a visitor without one."""


def test_the_stories_exports_flag_the_attempts(make_app, kit):
    app = make_app(study={"phases": ["writing"]})
    lines = ["Sam woke up.", "Sam walked out.", "Sam saw Dr. Lee.", "Sam paid.", "Sam left."]
    for query in PEOPLE:
        person = kit.Participant(app.test_client(), query)
        person.to_comparisons()  # consent and begin: the writing phase
        assert person.post_json("/api/story/submit", {"lines": lines}).status_code == 200
    researcher = app.test_client()
    kit.log_in(researcher)
    exported = [json.loads(line) for line in researcher.get("/researcher/stories.jsonl")
                .get_data(as_text=True).splitlines()]
    assert [story.get("prolific_attempts") for story in exported] == [2, 2, 1, None]
    listed = researcher.get("/researcher/stories.json").get_json()["stories"]
    assert [story["prolific_attempts"] for story in listed] == [2, 2, 1, None]
    page = researcher.get("/researcher/stories").get_data(as_text=True)
    assert page.count("repeated Prolific ID: 2 attempts") == 2


def test_the_plays_export_flags_the_attempts(make_app, kit, tmp_path, capsys):
    app = make_app(study={"phases": ["play"]})
    for query in PEOPLE:
        person = kit.Participant(app.test_client(), query)
        person.to_comparisons()  # consent and begin: the play phase
        play = person.client.get("/api/play").get_json()["play"]
        assert person.post_json(f"/api/plays/{play}/give-up", {}).status_code == 200
    out = tmp_path / "plays"
    assert main(["humans", "--db", str(app.extensions["quixote"].engine.url), "--out",
                 str(out)]) == 0
    assert "2 of them from a repeated Prolific ID" in capsys.readouterr().out
    entries = json.loads((out / "plays.json").read_text())["plays"]
    assert [entry.get("prolific_attempts") for entry in entries] == [2, 2, 1, None]
    assert len(load_plays(out)) == 4  # the index still reads back
