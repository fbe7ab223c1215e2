"""A real server process on loopback: kill -9 while 100 people play at once loses no
acknowledged step, and the study goes on where it was after a restart."""

from __future__ import annotations

import contextlib
import http.client
import json
import sqlite3

import pytest

PLAYERS = 100


def play(person, acknowledged: list, start_at: int = 1, steps: int = 60) -> None:
    """Walk east and west outside the House; record each acknowledged step."""
    status, data = person.request("GET", "/api/play")
    assert status == 200, data
    play_id = json.loads(data)["play"]
    person.play_id = play_id
    for number in range(start_at, start_at + steps):
        action = "Go outside" if number == 1 else ("Move east" if number % 2 else "Move west")
        status, data = person.request("POST", f"/api/plays/{play_id}/steps",
                                      {"step": number, "action": action})
        assert status == 200, data
        acknowledged.append((play_id, number, json.loads(data)["action"]))


def stored(database) -> dict[tuple[str, int], list[str]]:
    with sqlite3.connect(database) as connection:
        rows = connection.execute("SELECT play_id, step, action FROM play_steps").fetchall()
    found: dict[tuple[str, int], list[str]] = {}
    for play_id, step, action in rows:
        found.setdefault((play_id, step), []).append(action)
    return found


@pytest.mark.parametrize("server_kind", ("waitress", "granian"))
def test_kill_9_during_100_plays_loses_no_acknowledged_step(tmp_path, server_process,
                                                             http_participant, kit,
                                                             server_kind):
    database = tmp_path / "plays.sqlite3"
    design = kit.write_design(tmp_path, study={"phases": ["play"]}, play=kit.NO_STEP_FLOOR)
    server = server_process(database, design=design,
                            extra=("--sessions-per-address", "0", "--server", server_kind))
    acknowledged: list[tuple[str, int, str]] = []
    people = [http_participant(server.port, f"player{n}", seed=n) for n in range(PLAYERS)]

    def participate(person):
        # The server dies under it: a refused or reset connection (OSError), a response
        # cut off mid-body (http.client.HTTPException) or a failed status check.
        with contextlib.suppress(OSError, http.client.HTTPException, AssertionError):
            person.start()
            assert person.request("POST", "/consent", form={"choice": "agree"})[0] == 303
            assert person.request("POST", "/begin", form={})[0] == 303
            play(person, acknowledged)

    killed_with = kit.kill_under_load(server, people, participate, acknowledged, 400)
    assert 400 <= killed_with < 60 * PLAYERS, "the kill should land mid-play"
    found = stored(database)  # after the crash, before any restart
    missing = [(p, n, a) for p, n, a in acknowledged if found.get((p, n)) != [a]]
    assert missing == []
    with sqlite3.connect(database) as connection:
        assert connection.execute("PRAGMA integrity_check").fetchone() == ("ok",)
        players = connection.execute("SELECT count(*) FROM plays").fetchone()[0]
    assert players >= 50  # most players were playing when the server died (here: all 100)
    restarted = server_process(database, design=design,
                               extra=("--sessions-per-address", "0", "--server", server_kind))
    survivor = next(p for p in people if getattr(p, "play_id", None))
    survivor.reconnect(restarted.port)
    mine = [n for p, n, _ in acknowledged if p == survivor.play_id]
    with sqlite3.connect(database) as connection:
        done = connection.execute("SELECT steps FROM plays WHERE id = ?",
                                  (survivor.play_id,)).fetchone()[0]
    assert done >= max(mine, default=0)  # every acknowledged step, perhaps one more
    later: list = []
    play(survivor, later, start_at=done + 1, steps=5)  # resumes at the next step
    assert [n for _, n, _ in later] == list(range(done + 1, done + 6))
    for person in people:
        person.connection.close()
    found = stored(database)
    assert all(found.get((p, n)) == [a] for p, n, a in acknowledged + later)
