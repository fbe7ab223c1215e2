"""A real server process on loopback: 200 participants at once (the default server), and
kill -9 under load (each server)."""

from __future__ import annotations

import contextlib
import http.client
import sqlite3
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor

import pytest

LOAD_PARTICIPANTS = 200


def stored(database) -> dict[str, list[str]]:
    """``{comparison token: [answers]}`` read straight from the SQLite file."""
    with sqlite3.connect(database) as connection:
        rows = connection.execute("SELECT comparison_token, answer FROM answers").fetchall()
    found: dict[str, list[str]] = {}
    for token, answer in rows:
        found.setdefault(token, []).append(answer)
    return found


def test_200_participants_at_once_each_answer_stored_once_and_balanced(
        tmp_path, server_process, http_participant):
    database = tmp_path / "load.sqlite3"
    server = server_process(database)
    acknowledged: list[tuple[str, str]] = []
    people = [http_participant(server.port, f"load{n}", seed=n)
              for n in range(LOAD_PARTICIPANTS)]
    started = time.monotonic()
    with ThreadPoolExecutor(max_workers=LOAD_PARTICIPANTS) as pool:
        for future in [pool.submit(p.run, acknowledged, n % 4 == 0)
                       for n, p in enumerate(people)]:
            future.result()
    elapsed = time.monotonic() - started
    assert len(acknowledged) == 3 * LOAD_PARTICIPANTS
    found = stored(database)
    assert {token: answers[0] for token, answers in found.items()} == dict(acknowledged)
    assert all(len(answers) == 1 for answers in found.values())
    with sqlite3.connect(database) as connection:
        cells = Counter(connection.execute(
            "SELECT condition, other_agent, quixote_position FROM comparisons").fetchall())
        states = Counter(r[0] for r in connection.execute("SELECT state FROM sessions"))
    assert states == {"completed": LOAD_PARTICIPANTS}
    for condition in ("C1", "C2", "C3"):
        agents = [cells[(condition, a, 1)] + cells[(condition, a, 2)]
                  for a in ("baseline", "human")]
        assert sum(agents) == LOAD_PARTICIPANTS and max(agents) - min(agents) <= 1, cells
        four = [cells[(condition, a, p)] for a in ("baseline", "human") for p in (1, 2)]
        assert max(four) - min(four) <= 1, cells
    assert elapsed < 90


@pytest.mark.parametrize("server_kind", ("waitress", "granian"))
def test_kill_9_under_load_loses_no_acknowledged_answer(tmp_path, server_process,
                                                         http_participant, kit, server_kind):
    database = tmp_path / "crash.sqlite3"
    server = server_process(database,
                            extra=("--sessions-per-address", "0", "--server", server_kind))
    acknowledged: list[tuple[str, str]] = []
    people = [http_participant(server.port, f"crash{n}", seed=n) for n in range(80)]

    def participate(person):
        # The server dies under it: a refused or reset connection (OSError), a response
        # cut off mid-body (http.client.HTTPException) or a failed status check.
        with contextlib.suppress(OSError, http.client.HTTPException, AssertionError):
            person.run(acknowledged)

    killed_with = kit.kill_under_load(server, people, participate, acknowledged, 60,
                                      wait_seconds=60)
    assert 60 <= killed_with < 3 * len(people), "the kill should land mid-study"
    found = stored(database)  # after the crash, before any restart
    missing = [(t, a) for t, a in acknowledged if found.get(t) != [a]]
    assert missing == []
    with sqlite3.connect(database) as connection:
        assert connection.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    restarted = server_process(database)  # the study goes on where it was
    for person in people:
        person.reconnect(restarted.port)
    survivor = next(p for p in people if p.csrf and p.state()["state"] == "comparing")
    later: list[tuple[str, str]] = []
    survivor.finish(later)
    assert survivor.state()["state"] == "completed"
    for person in people:
        person.connection.close()
    found = stored(database)
    assert all(found.get(t) == [a] for t, a in acknowledged + later)
