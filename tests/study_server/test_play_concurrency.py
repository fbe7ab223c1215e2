"""Many plays stepped at once, every step sent twice, through two servers' engines on one
database (as two server processes would be): each step is acknowledged, stored once, and
the stored play is what the world's rules give for the steps in order. On SQLite and on a
real PostgreSQL."""

from __future__ import annotations

import threading

import pytest
from sqlalchemy import select, text

from agents.conditions import Condition
from agents.rules import Action, action_label, initial_state, is_examination, transition
from study_server import create_app
from study_server.phases.play.steps import play_engine
from study_server.phases.play.steps import world as play_world
from study_server.phases.play.storage import play_steps, plays
from study_server.phases.play.world_view import decode_state
from study_server.storage.db import create_study_engine

PLAYERS = 12
ROUTE = ["Go outside"] + ["Move east", "Move north", "Move west", "Move south"] * 6
"""Steps of every play (walking in a small square outside the house)."""
STEPS = len(ROUTE)


def clean_postgres(url: str) -> None:
    engine = create_study_engine(url)
    with engine.begin() as connection:
        connection.execute(text("DROP VIEW IF EXISTS answers_export"))
        for table in ("play_steps", "plays", "stories", "answers", "comparisons", "sessions",
                      "assignment_lock", "schema_version"):
            connection.execute(text(f"DROP TABLE IF EXISTS {table} CASCADE"))
    engine.dispose()


@pytest.fixture(params=["sqlite", "postgresql"])
def two_servers(request, tmp_path, replay_dir, kit):
    """Two applications (each its own engine, pool and group commit) on one database."""
    config = {"INSTANCE_PATH": tmp_path / "instance", "REPLAYS": str(replay_dir),
              "SECRET_KEY": kit.SECRET, "RESEARCHER_TOKEN": kit.TOKEN,
              "NEW_SESSIONS_PER_ADDRESS": 0,
              "DESIGN": kit.write_design(tmp_path, study={"phases": ["play"]}, play=kit.NO_STEP_FLOOR)}
    if request.param == "postgresql":
        config["DATABASE_URL"] = request.getfixturevalue("postgres_url")
        clean_postgres(config["DATABASE_URL"])
    apps = [create_app(config), create_app(config)]
    yield apps
    for app in apps:
        app.extensions["quixote"].engine.dispose()


def test_concurrent_duplicated_steps_of_many_plays_are_stored_once_and_in_order(
        two_servers, kit):
    first, second = two_servers
    players = []
    for _ in range(PLAYERS):
        person = kit.Participant(first.test_client())
        person.to_comparisons()  # consent, begin: the play starts
        players.append(person.client.get("/api/play").get_json()["play"])
    sessions = dict(kit.rows(first, select(plays.c.id, plays.c.session_id)))
    results: list[tuple[str, int, bool]] = []
    errors: list[BaseException] = []

    def player(app, play_id: str) -> None:
        engine = play_engine(app.extensions["quixote"])
        try:
            for number, label in enumerate(ROUTE, start=1):
                result = engine.step(sessions[play_id], play_id, number, label)
                results.append((play_id, result["step"], result["repeated"]))
        except BaseException as error:  # noqa: BLE001 (reported below)
            errors.append(error)

    # every play is sent twice at once, through one server and through the other
    threads = [threading.Thread(target=player, args=(app, play_id))
               for play_id in players for app in (first, second)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(120)
    assert not errors, errors[:3]
    assert not any(thread.is_alive() for thread in threads)
    assert len(results) == 2 * PLAYERS * STEPS
    stored_once = sorted((play_id, step) for play_id, step, repeated in results if not repeated)
    assert stored_once == sorted((p, n) for p in players for n in range(1, STEPS + 1))

    world = play_world()
    labels = {action_label(action): action for action in Action}
    for play_id in players:
        steps = kit.rows(first, select(play_steps.c.step, play_steps.c.action,
                                       play_steps.c.world_state)
                         .where(play_steps.c.play_id == play_id).order_by(play_steps.c.step))
        condition, count, state = kit.rows(first, select(
            plays.c.condition, plays.c.steps, plays.c.world_state)
            .where(plays.c.id == play_id))[0]
        assert [row.step for row in steps] == list(range(1, STEPS + 1)) and count == STEPS
        expected = initial_state(world)
        for row, label in zip(steps, ROUTE, strict=True):  # re-simulated, independently
            succeeds = Condition(condition).exam_succeeds(expected.examinations)
            assert not is_examination(expected, labels[label])
            expected = transition(world, expected, labels[label], exam_succeeds=succeeds)
            assert row.action.startswith(label) and decode_state(world, row.world_state) == expected
        assert decode_state(world, state) == expected
