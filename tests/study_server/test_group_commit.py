"""Group commit: queued writes share one transaction, yet each succeeds or fails alone, and
nothing is acknowledged before its commit. On SQLite and on a real PostgreSQL, where two
servers' batches that lock rows in opposite orders are run again rather than refused."""

from __future__ import annotations

import random
import secrets
import threading
import time

import pytest
from sqlalchemy import event, text
from sqlalchemy.exc import IntegrityError, OperationalError

from study_server.storage.db import create_study_engine, read_transaction, sqlite_url
from study_server.storage.group_commit import MAX_RETRIES, RETRY_PAUSE_MS, GroupCommit

QUEUED = 10


@pytest.fixture(params=["sqlite", "postgresql"])
def engine_and_table(request, tmp_path):
    """An engine and a fresh one-column table on it."""
    if request.param == "sqlite":
        engine = create_study_engine(sqlite_url(tmp_path / "g.db"))
    else:
        engine = create_study_engine(request.getfixturevalue("postgres_url"))
    table = f"group_commit_{secrets.token_hex(4)}"
    with engine.begin() as connection:
        connection.execute(text(f"CREATE TABLE {table} (k TEXT PRIMARY KEY)"))
    yield engine, table
    engine.dispose()


def rows(engine, table) -> set[str]:
    with read_transaction(engine) as connection:
        return {k for (k,) in connection.execute(text(f"SELECT k FROM {table}"))}


def insert(table: str, key: str, fail: bool = False):
    """A piece of work that inserts ``key`` (and then raises, if ``fail``)."""
    def work(connection):
        connection.execute(text(f"INSERT INTO {table} (k) VALUES (:k)"), {"k": key})
        if fail:
            raise LookupError(f"refused {key}")
        return key
    return work


def run_queued_behind_a_blocker(writes: GroupCommit, table: str, works: list,
                                blocker_key: str = "blocker") -> list:
    """Hold the writer in a first piece of work (inserting ``blocker_key``) until ``works``
    are all queued behind it; return each one's result or exception, in order."""
    running, release = threading.Event(), threading.Event()

    def blocker(connection):
        running.set()
        release.wait(30)
        return insert(table, blocker_key)(connection)

    first = threading.Thread(target=writes.run, args=(blocker,))
    first.start()
    assert running.wait(30)
    outcomes: list = [None] * len(works)

    def submit(n):
        try:
            outcomes[n] = writes.run(works[n])
        except Exception as error:  # noqa: BLE001
            outcomes[n] = error

    threads = [threading.Thread(target=submit, args=(n,)) for n in range(len(works))]
    for thread in threads:
        thread.start()
    deadline = time.monotonic() + 30
    while writes.queued < len(works) and time.monotonic() < deadline:
        time.sleep(0.005)
    assert writes.queued == len(works)
    release.set()
    for thread in (first, *threads):
        thread.join(30)
    return outcomes


def test_queued_writes_share_one_commit_and_each_gets_its_own_result(engine_and_table):
    engine, table = engine_and_table
    commits = []
    event.listen(engine, "commit", lambda connection: commits.append(1))
    writes = GroupCommit(engine)
    keys = [f"k{n}" for n in range(QUEUED)]
    outcomes = run_queued_behind_a_blocker(writes, table, [insert(table, k) for k in keys])
    assert outcomes == keys
    assert len(commits) == 2  # the blocker's batch, then all ten together
    assert rows(engine, table) == {"blocker", *keys}


def test_a_failing_write_is_rolled_back_alone_and_raises_only_in_its_own_request(
        engine_and_table):
    engine, table = engine_and_table
    writes = GroupCommit(engine)
    works = [insert(table, f"k{n}", fail=n in (3, 7)) for n in range(QUEUED)]
    outcomes = run_queued_behind_a_blocker(writes, table, works)
    for n, outcome in enumerate(outcomes):
        if n in (3, 7):
            assert isinstance(outcome, LookupError) and str(outcome) == f"refused k{n}"
        else:
            assert outcome == f"k{n}"
    assert rows(engine, table) == {"blocker"} | {f"k{n}" for n in range(QUEUED)
                                                 if n not in (3, 7)}
    # a later piece of work sees what the earlier ones of its batch wrote
    duplicate = run_queued_behind_a_blocker(
        writes, table, [insert(table, "d"), insert(table, "d")], blocker_key="blocker 2")
    assert duplicate[0] == "d" and isinstance(duplicate[1], IntegrityError)
    assert "d" in rows(engine, table)


def test_a_failed_commit_fails_every_write_of_its_batch_and_stores_none(engine_and_table):
    engine, table = engine_and_table
    writes = GroupCommit(engine)
    assert writes.run(insert(table, "before")) == "before"
    failing = {"on": True}

    def refuse_commit(connection):
        if failing["on"]:
            raise OSError("disk full")

    event.listen(engine, "commit", refuse_commit)
    with pytest.raises(OSError, match="disk full"):
        writes.run(insert(table, "lost"))
    failing["on"] = False
    assert writes.run(insert(table, "after")) == "after"  # the writer goes on
    assert rows(engine, table) == {"before", "after"}


def test_batches_are_capped_and_the_cap_is_validated(tmp_path):
    engine = create_study_engine(sqlite_url(tmp_path / "g.db"))
    with engine.begin() as connection:
        connection.execute(text("CREATE TABLE t (k TEXT PRIMARY KEY)"))
    commits = []
    event.listen(engine, "commit", lambda connection: commits.append(1))
    writes = GroupCommit(engine, max_batch=4)
    outcomes = run_queued_behind_a_blocker(writes, "t",
                                           [insert("t", f"k{n}") for n in range(QUEUED)])
    assert outcomes == [f"k{n}" for n in range(QUEUED)]
    assert len(commits) == 1 + 3  # the blocker, then 4 + 4 + 2
    assert len(rows(engine, "t")) == 1 + QUEUED
    for bad in (0, -1, 2.5, "8", True):
        with pytest.raises(ValueError, match="max_batch"):
            GroupCommit(engine, max_batch=bad)


def test_without_load_a_write_runs_in_its_own_thread_and_no_thread_is_kept(tmp_path):
    engine = create_study_engine(sqlite_url(tmp_path / "g.db"))
    with engine.begin() as connection:
        connection.execute(text("CREATE TABLE t (k TEXT PRIMARY KEY)"))
    threads_before = threading.active_count()
    writes = GroupCommit(engine)
    ran_in: list[int] = []

    def work(connection):
        ran_in.append(threading.get_ident())
        return insert("t", f"k{len(ran_in)}")(connection)

    assert [writes.run(work) for _ in range(3)] == ["k1", "k2", "k3"]
    assert ran_in == [threading.get_ident()] * 3
    assert threading.active_count() == threads_before
    assert rows(engine, "t") == {"k1", "k2", "k3"}


def test_a_write_alone_in_its_batch_fails_alone_without_a_savepoint(engine_and_table):
    engine, table = engine_and_table
    writes = GroupCommit(engine)
    sent: list[str] = []  # every statement SQLite runs, the driver's own ones too
    if engine.dialect.name == "sqlite":
        engine.dispose()
        event.listen(engine, "connect",
                     lambda connection, _record: connection.set_trace_callback(sent.append))
    with pytest.raises(LookupError, match="refused lost"):
        writes.run(insert(table, "lost", fail=True))
    assert writes.run(insert(table, "kept")) == "kept"
    assert rows(engine, table) == {"kept"}  # the failed write's insert was rolled back
    assert not [s for s in sent if "SAVEPOINT" in s.upper()]
    assert engine.dialect.name != "sqlite" or any("INSERT" in s for s in sent)


def test_the_lead_passes_on_and_no_write_is_ever_lost(tmp_path):
    engine = create_study_engine(sqlite_url(tmp_path / "g.db"))
    with engine.begin() as connection:
        connection.execute(text("CREATE TABLE t (k TEXT PRIMARY KEY)"))
    writes = GroupCommit(engine, max_batch=3)  # the lead passes on often
    done: list[str] = []

    def writer(name):
        for n in range(50):
            done.append(writes.run(insert("t", f"{name}-{n}")))
            time.sleep(0.0005 * (n % 4))

    threads = [threading.Thread(target=writer, args=(name,), daemon=True) for name in "abcd"]
    for thread in threads:
        thread.start()
    deadline = time.monotonic() + 30
    for thread in threads:
        thread.join(max(0.0, deadline - time.monotonic()))
    assert not any(thread.is_alive() for thread in threads), "a write was never committed"
    assert len(done) == 200 and rows(engine, "t") == set(done)


@pytest.fixture
def two_postgres_servers(postgres_url):
    """Two engines on one PostgreSQL (as two server processes have) and a table of two
    counters, ``x`` and ``y``."""
    engines = [create_study_engine(postgres_url), create_study_engine(postgres_url)]
    table = f"group_commit_{secrets.token_hex(4)}"
    with engines[0].begin() as connection:
        connection.execute(text(f"CREATE TABLE {table} (k TEXT PRIMARY KEY, n INTEGER)"))
        connection.execute(text(f"INSERT INTO {table} VALUES ('x', 0), ('y', 0)"))
    yield engines, table
    for engine in engines:
        engine.dispose()


def counters(engine, table) -> dict[str, int]:
    with read_transaction(engine) as connection:
        return dict(connection.execute(text(f"SELECT k, n FROM {table}")).all())


def test_a_deadlock_between_two_servers_batches_is_run_again_not_refused(
        two_postgres_servers):
    (engine_a, engine_b), table = two_postgres_servers
    both_hold_one = threading.Barrier(2)
    runs: list[str] = []

    def bump_both(first: str, second: str):
        def work(connection):
            runs.append(first)
            connection.execute(text(f"UPDATE {table} SET n = n + 1 WHERE k = :k"),
                               {"k": first})
            if runs.count(first) == 1:  # the first time, each holds one row: a deadlock
                both_hold_one.wait(30)
            connection.execute(text(f"UPDATE {table} SET n = n + 1 WHERE k = :k"),
                               {"k": second})
            return first
        return work

    outcomes: dict[str, object] = {}

    def submit(writes, first, second):
        try:
            outcomes[first] = writes.run(bump_both(first, second))
        except Exception as error:  # noqa: BLE001
            outcomes[first] = error

    threads = [threading.Thread(target=submit, args=(GroupCommit(engine_a), "x", "y")),
               threading.Thread(target=submit, args=(GroupCommit(engine_b), "y", "x"))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(60)
    assert outcomes == {"x": "x", "y": "y"}
    assert len(runs) > 2  # one of them was refused by the lock conflict and ran again
    assert counters(engine_a, table) == {"x": 2, "y": 2}  # the refused run left nothing


def test_work_refused_by_lock_conflicts_every_time_fails_after_the_retries(
        two_postgres_servers):
    (engine_a, engine_b), table = two_postgres_servers
    runs: list[int] = []

    def bump_x(connection):
        runs.append(1)
        connection.execute(text(f"UPDATE {table} SET n = n + 1 WHERE k = 'x'"))

    class RecordedPauses(random.Random):
        ranges: list[tuple[float, float]] = []

        def uniform(self, a, b):
            self.ranges.append((a, b))
            return super().uniform(a, b)

    writes = GroupCommit(engine_a)
    writes._pauses = RecordedPauses(0)
    holder = engine_b.connect()
    holder.execute(text(f"SELECT n FROM {table} WHERE k = 'x' FOR UPDATE"))  # held on
    try:
        with pytest.raises(OperationalError, match="lock timeout"):
            writes.run(bump_x)
    finally:
        holder.rollback()
        holder.close()
    assert len(runs) == 1 + MAX_RETRIES
    assert counters(engine_a, table) == {"x": 0, "y": 0}
    # Before each run again, a pause drawn from a range that doubles with each retry.
    assert RecordedPauses.ranges == [(0, RETRY_PAUSE_MS * 2 ** n) for n in range(MAX_RETRIES)]
