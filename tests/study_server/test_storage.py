"""Storage: SQLite's durability settings, the versioned schema, assignment under concurrency,
and the same code on a real PostgreSQL."""

from __future__ import annotations

import dataclasses
import os
import random
import sys
import threading
from collections import Counter

import pytest
from sqlalchemy import func, select, text

from analysis.answers_schema import column_names
from analysis.loading import load_answers_from_db
from study_server.design import load_design
from study_server.phases.comparisons.assignment import assign, assigned_counts
from study_server.phases.comparisons.storage import comparisons
from study_server.storage.db import (
    create_study_engine,
    now_iso,
    read_transaction,
    sqlite_url,
    write_transaction,
)
from study_server.storage.schema import SCHEMA_VERSION, init_db
from study_server.storage.tables import schema_version, sessions


def test_sqlite_runs_in_wal_with_foreign_keys_busy_timeout_and_full_sync(tmp_path):
    engine = create_study_engine(sqlite_url(tmp_path / "s.db"))
    with engine.connect() as connection:
        pragma = {name: connection.exec_driver_sql(f"PRAGMA {name}").scalar()
                  for name in ("journal_mode", "foreign_keys", "busy_timeout", "synchronous")}
    assert pragma == {"journal_mode": "wal", "foreign_keys": 1, "busy_timeout": 20000,
                      "synchronous": 2}  # 2 is FULL


def test_schema_is_versioned_idempotent_and_refuses_a_newer_database(tmp_path):
    engine = create_study_engine(sqlite_url(tmp_path / "s.db"))
    assert init_db(engine) == init_db(engine) == SCHEMA_VERSION
    with read_transaction(engine) as connection:
        assert connection.scalar(select(func.count()).select_from(schema_version)) == 1
        view = connection.execute(text("SELECT * FROM answers_export"))
        assert tuple(view.keys()) == column_names()
    with write_transaction(engine) as connection:
        connection.execute(schema_version.insert().values(version=SCHEMA_VERSION + 1,
                                                          applied_at=now_iso()))
    with pytest.raises(ValueError, match=f"version {SCHEMA_VERSION + 1} is newer"):
        init_db(engine)


def test_a_version_1_database_is_migrated_with_its_rows_kept(tmp_path):
    path = tmp_path / "v1.db"
    engine = create_study_engine(sqlite_url(path))
    init_db(engine)
    with write_transaction(engine) as connection:  # back to what version 1 created
        connection.exec_driver_sql("DROP VIEW answers_export")
        connection.exec_driver_sql("DROP INDEX ix_sessions_address_created")
        for table, column in (("sessions", "address_key"),
                              ("comparisons", "first_server_seconds"),
                              ("comparisons", "second_server_seconds"),
                              ("answers", "step_counter")):
            connection.exec_driver_sql(f"ALTER TABLE {table} DROP COLUMN {column}")
        connection.exec_driver_sql("UPDATE schema_version SET version = 1")
        add_session(connection, "completed", None, False)
    engine.dispose()
    engine = create_study_engine(sqlite_url(path))
    assert init_db(engine) == SCHEMA_VERSION
    with read_transaction(engine) as connection:
        versions = [row[0] for row in connection.execute(select(schema_version.c.version)
                                                         .order_by(schema_version.c.version))]
        kept = connection.execute(select(sessions.c.state, sessions.c.address_key)).all()
        indexes = {row[1] for row in connection.exec_driver_sql("PRAGMA index_list(sessions)")}
        view = connection.execute(text("SELECT * FROM answers_export"))
        assert tuple(view.keys()) == column_names()
    assert versions == list(range(1, SCHEMA_VERSION + 1)) and kept == [("completed", None)]
    assert "ix_sessions_address_created" in indexes
    engine.dispose()


def test_a_new_sqlite_file_is_readable_by_its_owner_only(tmp_path):
    import stat

    engine = create_study_engine(sqlite_url(tmp_path / "private.db"))
    init_db(engine)
    for name in ("private.db", "private.db-wal", "private.db-shm"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o600, name
    engine.dispose()


@pytest.mark.skipif(sys.platform == "win32", reason="no fcntl: SQLite's busy timeout alone")
def test_a_writer_waits_for_another_process_holding_the_write_lock_file(tmp_path):
    import fcntl
    import stat

    engine = create_study_engine(sqlite_url(tmp_path / "shared.db"))
    init_db(engine)
    lock = tmp_path / "shared.db-writer.lock"
    assert stat.S_IMODE(lock.stat().st_mode) == 0o600
    other = os.open(lock, os.O_RDWR)  # another open file: as another process would hold it
    fcntl.flock(other, fcntl.LOCK_EX)
    written = threading.Event()

    def write() -> None:
        with write_transaction(engine) as connection:
            add_session(connection)
        written.set()

    writer = threading.Thread(target=write)
    writer.start()
    assert not written.wait(0.5)  # queued on the lock file, not writing
    fcntl.flock(other, fcntl.LOCK_UN)
    os.close(other)
    writer.join(timeout=30)
    assert written.is_set()
    with read_transaction(engine) as connection:
        assert connection.scalar(select(func.count()).select_from(sessions)) == 1
    engine.dispose()


def test_an_old_answers_export_view_is_rebuilt_with_this_codes_columns(tmp_path):
    engine = create_study_engine(sqlite_url(tmp_path / "s.db"))
    init_db(engine)
    with write_transaction(engine) as connection:  # a view left by an older version
        connection.exec_driver_sql("DROP VIEW answers_export")
        connection.exec_driver_sql("CREATE VIEW answers_export AS SELECT id AS answer_id "
                                   "FROM answers")
    init_db(engine)
    with read_transaction(engine) as connection:
        view = connection.execute(text("SELECT * FROM answers_export"))
        assert tuple(view.keys()) == column_names()


def test_foreign_keys_are_enforced(tmp_path):
    from sqlalchemy.exc import IntegrityError

    engine = create_study_engine(sqlite_url(tmp_path / "s.db"))
    init_db(engine)
    with pytest.raises(IntegrityError), write_transaction(engine) as connection:
        connection.execute(comparisons.insert().values(
            token="t", session_id="nobody", position=1, condition="C1", other_agent="human",
            quixote_position=1, first_sha256="a", second_sha256="b"))


def test_bad_database_urls_are_refused():
    with pytest.raises(ValueError, match="expected sqlite or postgresql"):
        create_study_engine("mysql://localhost/x")
    with pytest.raises(ValueError, match="in memory"):
        create_study_engine("sqlite://")


def add_session(connection, state="comparing", updated_at=None, preview=False) -> str:
    sid = f"s{random.getrandbits(64)}"
    now = updated_at or now_iso()
    connection.execute(sessions.insert().values(
        id=sid, participant=sid, preview=preview, state=state, created_at=now,
        updated_at=now, design_sha256="d"))
    return sid


def assign_and_store(engine, design, rng) -> None:
    with write_transaction(engine) as connection:
        sid = add_session(connection)
        for position, pair in enumerate(assign(connection, design, rng), start=1):
            connection.execute(comparisons.insert().values(
                token=f"{sid}-{position}", session_id=sid, position=position,
                condition=pair.condition, other_agent=pair.other_agent,
                quixote_position=pair.quixote_position, first_sha256="a", second_sha256="b"))


def spread(engine, design) -> dict[str, int]:
    """Per condition, max - min over the agents, and over the four agent x position cells."""
    with read_transaction(engine) as connection:
        counts = assigned_counts(connection, design)
    result = {}
    for condition in design.conditions:
        agents = [sum(counts[(condition, a, p)] for p in (1, 2)) for a in ("baseline", "human")]
        cells = [counts[(condition, a, p)] for a in ("baseline", "human") for p in (1, 2)]
        result[condition] = (max(agents) - min(agents), max(cells) - min(cells))
    return result


def concurrent_assignments(engine, design, n_threads=8, per_thread=12):
    errors = []

    def worker(seed):
        rng = random.Random(seed)
        try:
            for _ in range(per_thread):
                assign_and_store(engine, design, rng)
        except Exception as error:  # noqa: BLE001 - reported by the assertion below
            errors.append(error)

    threads = [threading.Thread(target=worker, args=(seed,)) for seed in range(n_threads)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []


def test_balanced_assignment_under_concurrency_on_sqlite(tmp_path):
    engine = create_study_engine(sqlite_url(tmp_path / "s.db"))
    init_db(engine)
    design = load_design()
    concurrent_assignments(engine, design)
    assert all(agent <= 1 and cell <= 1 for agent, cell in spread(engine, design).values())


def test_abandoned_and_preview_sessions_do_not_count(tmp_path):
    engine = create_study_engine(sqlite_url(tmp_path / "s.db"))
    init_db(engine)
    design = load_design()
    stale = now_iso(-60.0 * design.abandon_after_minutes - 5)
    with write_transaction(engine) as connection:
        for state, updated, preview in [("comparing", stale, False), ("comparing", None, True),
                                        ("completed", None, False)]:
            sid = add_session(connection, state, updated, preview)
            connection.execute(comparisons.insert().values(
                token=sid, session_id=sid, position=1, condition="C1", other_agent="human",
                quixote_position=1, first_sha256="a", second_sha256="b"))
        counts = assigned_counts(connection, design)
        # the completed session's comparison has no answer: it does not count either
        assert counts == Counter()
        rng = random.Random(1)
        picked = Counter(assign(connection, design, rng)[0].other_agent for _ in range(20))
    assert set(picked) == {"baseline", "human"}  # ties broken at random, not always first


def test_random_assignment_uses_both_agents_and_positions(tmp_path):
    engine = create_study_engine(sqlite_url(tmp_path / "s.db"))
    init_db(engine)
    design = dataclasses.replace(load_design(), assignment="random")
    rng = random.Random(7)
    with write_transaction(engine) as connection:
        seen = Counter((p.other_agent, p.quixote_position)
                       for _ in range(200) for p in assign(connection, design, rng))
    assert len(seen) == 4 and min(seen.values()) > 100  # 600 draws, 150 expected per cell


def test_the_study_runs_on_postgresql(postgres_url, replay_dir, tmp_path, kit):
    from study_server import create_app

    engine = create_study_engine(postgres_url)
    with engine.begin() as connection:  # a clean database for this test
        connection.execute(text("DROP VIEW IF EXISTS answers_export"))
        for table in ("play_steps", "plays", "stories", "answers", "comparisons", "sessions",
                      "researcher_sessions", "assignment_lock", "schema_version"):
            connection.execute(text(f"DROP TABLE IF EXISTS {table} CASCADE"))
    app = create_app({"INSTANCE_PATH": tmp_path / "i", "REPLAYS": str(replay_dir),
                      "DATABASE_URL": postgres_url, "SECRET_KEY": kit.SECRET,
                      "RESEARCHER_TOKEN": kit.TOKEN, "DESIGN": kit.write_design(
                          tmp_path, stimulus={"playback_speed": kit.FAST_SPEED})})
    link = "?PROLIFIC_PID=pg1&STUDY_ID=s1&SESSION_ID=a1"
    try:
        person = kit.Participant(app.test_client(), link)
        person.to_comparisons()
        tokens = kit.walk(person, ("first", "second", "both"))
        assert person.answer(tokens[0], "first").get_json()["repeated"] is True
        assert person.answer(tokens[0], "both").status_code == 409
        again = kit.Participant(app.test_client(), link)
        assert again.state()["state"] == "completed"
        assert len(load_answers_from_db(postgres_url)) == 3
        researcher = app.test_client()  # a login kept in PostgreSQL, ended by logout
        assert kit.log_in(researcher).status_code == 303
        thief = app.test_client()
        thief.set_cookie("study_session", researcher.get_cookie("study_session").value)
        assert thief.get("/researcher/answers.csv").status_code == 200
        csrf = kit.csrf_of(researcher.get("/researcher/").get_data(as_text=True))
        assert researcher.post("/researcher/logout", data={"csrf_token": csrf}).status_code == 303
        assert thief.get("/researcher/answers.csv").status_code == 403
        design = load_design()
        concurrent_assignments(app.extensions["quixote"].engine, design, n_threads=6,
                               per_thread=8)
        assert all(agent <= 1 and cell <= 1 for agent, cell in spread(engine, design).values())
    finally:
        app.extensions["quixote"].engine.dispose()
        engine.dispose()
