"""The play phase over HTTP (Flask's test client): a whole journey with a play, the
server's authority over every step, bad input refused with nothing stored, balanced
conditions, the researcher's view, and the export of plays as replays."""

from __future__ import annotations

import pytest
from sqlalchemy import select

from agents.policies import HumanPolicy
from agents.rollout import rollout
from agents.scenario import Scenario
from study_server.phases.play.storage import play_steps, plays
from study_server.storage.tables import sessions


@pytest.fixture(scope="module")
def scenario():
    return Scenario()


def bare(label: str) -> str:
    """The label a client sends: ``Go inside Bank`` -> ``Go inside``."""
    return " ".join(label.split()[:2]) if label.startswith(("Go inside", "Go outside")) else label


@pytest.fixture(scope="module")
def winning(scenario) -> dict[str, list[str]]:
    """Per condition, the scripted human's actions as a client sends them."""
    human = HumanPolicy(scenario.story_mdp)
    return {c: [bare(a) for a in rollout(human, c, scenario.tree, scenario.mapping).actions]
            for c in ("C1", "C2", "C3")}


def play_design(**play):
    return {"study": {"phases": ["play", "comparisons"]}, **({"play": play} if play else {})}


def start_playing(kit, app):
    person = kit.Participant(app.test_client())
    person.to_comparisons()  # consent, then begin: the first phase is the play
    state = person.state()
    assert (state["state"], state["phase"]) == ("playing", "play")
    view = person.client.get("/api/play").get_json()
    return person, view


def condition_of(kit, app, play_id: str) -> str:
    return kit.rows(app, select(plays.c.condition).where(plays.c.id == play_id))[0][0]


def send(person, play_id: str, number: int, action: str):
    return person.post_json(f"/api/plays/{play_id}/steps", {"step": number, "action": action})


def play_through(person, play_id: str, labels, first: int = 1) -> list[dict]:
    results = []
    for number, label in enumerate(labels, start=first):
        response = send(person, play_id, number, label)
        assert response.status_code == 200, response.get_json()
        results.append(response.get_json())
    return results


def test_a_play_before_the_comparisons_walks_the_whole_journey(make_app, kit, winning):
    app = make_app(**play_design())
    person = kit.Participant(app.test_client())
    page = person.client.get("/study").get_data(as_text=True)
    assert 'id="play-consent"' in page and "every step you" in page
    person.to_comparisons()
    assert "Start playing" not in person.client.get("/study").get_data(as_text=True)
    view = person.client.get("/api/play").get_json()
    assert view["steps"] == 0 and view["ended"] is None and len(view["frames"]) == 1
    assert "condition" not in view and set(view["map"]) == {"width", "height", "walls",
                                                            "buildings"}
    assert view["state"]["available"] == ["Go outside"]
    condition = condition_of(kit, app, view["play"])
    results = play_through(person, view["play"], winning[condition])
    # blind: what the player's browser gets is a whitelist, never the condition
    assert all(set(r) == {"play", "step", "action", "changed", "caption", "state", "ended",
                          "repeated"} for r in results)
    assert set(view) == {"play", "steps", "step_limit", "min_step_seconds", "ended", "state",
                         "caption", "frames", "map", "controls"}
    assert view["controls"] == {"moves": [
        {"label": "Move north", "step": [0, -1]}, {"label": "Move south", "step": [0, 1]},
        {"label": "Move east", "step": [1, 0]}, {"label": "Move west", "step": [-1, 0]}],
        "enter": "Go inside", "exit": "Go outside"}
    assert [b["colour"] for b in view["map"]["buildings"]][:2] == ["#e07a5f", "#81b29a"]
    assert set(view["state"]) == {"x", "y", "inside", "inventory", "carrying", "available"}
    assert [r["step"] for r in results] == list(range(1, len(results) + 1))
    assert all(r["ended"] is None for r in results[:-1]) and results[-1]["ended"] == "home"
    assert results[-1]["caption"].startswith("Go inside House: the errand is done, carrying")
    assert results[-1]["caption"].endswith(("weak" if condition == "C3" else "strong")
                                           + " drugs")
    exams = [r["caption"] for r in results if r["action"] == "Get examined"]
    expected = {"C1": ["Get examined: examination succeeds"],
                "C2": ["Get examined: examination fails", "Get examined: examination succeeds"],
                "C3": ["Get examined: examination fails"] * 2}[condition]
    assert exams == expected
    assert person.state()["state"] == "comparing"  # the last step moved the journey on
    kit.walk(person)
    assert person.state()["state"] == "completed"
    stored = kit.rows(app, select(play_steps.c.step, play_steps.c.action)
                      .order_by(play_steps.c.step))
    assert [a for _, a in stored] == [r["action"] for r in results]
    assert kit.rows(app, select(plays.c.state, plays.c.steps)) == [("home", len(results))]


def test_a_reload_resumes_the_play_where_it_was(make_app, kit, winning):
    app = make_app(**play_design())
    person, view = start_playing(kit, app)
    play_through(person, view["play"], winning["C1"][:7])
    again = person.client.get("/api/play").get_json()
    assert again["steps"] == 7 and len(again["frames"]) == 8
    last = {k: v for k, v in again["frames"][-1].items() if k != "caption"}
    assert last == again["state"]
    assert again["frames"][-1]["caption"] == again["caption"]
    assert again["state"]["inside"] is None and again["state"]["available"][0] == "Move north"
    page = person.client.get("/study").get_data(as_text=True)
    assert 'data-phase="play"' in page


def test_conditions_are_assigned_balanced_across_players(make_app, kit):
    app = make_app(**play_design())
    for _ in range(7):
        start_playing(kit, app)
    counts = sorted(c for (c,) in kit.rows(app, select(plays.c.condition)))
    assert [counts.count(c) for c in ("C1", "C2", "C3")] in ([3, 2, 2], [2, 3, 2], [2, 2, 3])


def test_bad_steps_are_refused_with_a_reason_and_store_nothing(make_app, kit):
    app = make_app(**play_design())
    person, view = start_playing(kit, app)
    other, other_view = start_playing(kit, app)
    play_id = view["play"]
    assert send(person, play_id, 1, "Go outside").status_code == 200
    before = kit.snapshot(app)
    cases = [
        (1, "Move north", 409, "step 1 is already stored as 'Go outside House'"),
        (3, "Move north", 409, "step 3 is out of order; expected step 2"),
        (2, "Fly north", 400, "'Fly north' is not an action of Pharmacy World"),
        (2, "Go inside Bank", 400, "is not an action of Pharmacy World"),
        (2, "Request money", 409, "'Request money' is not available outside"),
        (0, "Move north", 400, "step 0 is not valid"),
        (True, "Move north", 400, "step True is not valid"),
        ("2", "Move north", 400, "step '2' is not valid"),
        (2, None, 400, "action None is not an action"),
    ]
    for number, action, status, reason in cases:
        response = send(person, play_id, number, action)
        assert response.status_code == status, (number, action, response.get_json())
        assert reason in response.get_json()["error"]
    response = send(other, play_id, 2, "Move north")
    assert response.status_code == 403 and "another participant" in response.get_json()["error"]
    response = person.post_json(f"/api/plays/{play_id}/steps",
                                {"step": 2, "action": "Move north", "extra": 1})
    assert response.status_code == 400 and "'extra'" in response.get_json()["error"]
    response = person.client.post(f"/api/plays/{play_id}/steps",
                                  json={"step": 2, "action": "Move north"})
    assert response.status_code == 403 and "CSRF" in response.get_json()["error"]
    assert send(person, "nope", 2, "Move north").status_code == 404
    assert kit.snapshot(app) == before
    # a retried step is acknowledged again and stored once
    repeated = send(person, play_id, 1, "Go outside")
    assert repeated.status_code == 200 and repeated.get_json()["repeated"] is True
    assert kit.snapshot(app) == before
    assert other_view["play"] != play_id


def test_a_flood_of_steps_ends_at_the_step_limit(make_app, kit):
    app = make_app(study={"phases": ["play"]}, play={"step_limit": 5})
    person, view = start_playing(kit, app)
    results = play_through(person, view["play"], ["Go outside"] + ["Move north"] * 4)
    assert results[-1]["ended"] == "step_limit"
    before = kit.snapshot(app)
    for number in (6, 7, 50):
        response = send(person, view["play"], number, "Move north")
        assert response.status_code == 409
        assert "the play has ended (step_limit)" in response.get_json()["error"]
    assert kit.snapshot(app) == before
    assert kit.rows(app, select(plays.c.state, plays.c.steps)) == [("step_limit", 5)]
    assert person.state()["state"] == "completed"  # a play-only study ends with the play


def test_giving_up_and_leaving_early_are_stored(make_app, kit):
    app = make_app(**play_design())
    person, view = start_playing(kit, app)
    play_through(person, view["play"], ["Go outside", "Move east"])
    response = person.post_json(f"/api/plays/{view['play']}/give-up", {})
    assert response.get_json() == {"play": view["play"], "ended": "gave_up", "steps": 2}
    assert person.state()["state"] == "comparing"
    assert send(person, view["play"], 3, "Move east").status_code == 409
    leaver, left = start_playing(kit, app)
    play_through(leaver, left["play"], ["Go outside"])
    assert leaver.form("/leave").status_code == 303
    assert leaver.state()["state"] == "ended_early"
    response = send(leaver, left["play"], 2, "Move east")
    assert response.status_code == 409  # the play stays as it was left
    states = dict(kit.rows(app, select(plays.c.id, plays.c.state)))
    assert states == {view["play"]: "gave_up", left["play"]: "playing"}


def test_the_play_routes_refuse_outside_the_play_phase(make_app, kit):
    app = make_app(study={"phases": ["comparisons", "play"]})
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    assert person.client.get("/api/play").get_json()["play"] is None
    kit.walk(person)
    assert person.state()["state"] == "playing"  # after the comparisons, the play
    view = person.client.get("/api/play").get_json()
    assert view["play"] and view["steps"] == 0


def test_the_default_design_has_no_play(app, kit):
    person = kit.Participant(app.test_client())
    assert app.extensions["quixote"].design.phases == ("comparisons",)
    assert 'id="play-consent"' not in person.client.get("/study").get_data(as_text=True)


def test_the_researcher_sees_plays_and_previews_are_marked(make_app, kit):
    app = make_app(study={"phases": ["play"]})
    start_playing(kit, app)
    researcher = app.test_client()
    kit.log_in(researcher)
    page = researcher.get("/researcher/").get_data(as_text=True)
    assert "plays.json" in page
    csrf = kit.csrf_of(page)
    researcher.post("/researcher/preview", data={"csrf_token": csrf})
    researcher.post("/consent", data={"csrf_token": csrf, "choice": "agree"})
    researcher.post("/begin", data={"csrf_token": csrf})
    data = researcher.get("/researcher/plays.json").get_json()
    assert sum(sum(row.values()) for row in data["counts"].values()) == 1  # no preview
    assert sorted(p["preview"] for p in data["plays"]) == [False, True]
    assert app.test_client().get("/researcher/plays.json").status_code == 403
    preview_rows = kit.rows(app, select(plays.c.preview, sessions.c.preview).join(
        sessions, sessions.c.id == plays.c.session_id))
    assert all(a == b for a, b in preview_rows)
    preview_play = next(p for p in data["plays"] if p["preview"])
    assert preview_play["state"] == "playing"
    view = researcher.get("/api/play").get_json()
    assert researcher.post(f"/api/plays/{view['play']}/give-up",
                           headers={"X-CSRF-Token": csrf}).status_code == 200
    from study_server.phases.play.storage import finished_plays

    engine = app.extensions["quixote"].engine
    assert finished_plays(engine) == []  # the researcher's walk-through is no data
    assert [p.preview for p in finished_plays(engine, include_preview=True)] == [True]


@pytest.mark.parametrize("old_version", [1, 3])
def test_an_older_database_gains_the_play_tables(tmp_path, old_version):
    from sqlalchemy import inspect

    from study_server.storage.db import create_study_engine, now_iso, sqlite_url
    from study_server.storage.schema import SCHEMA_VERSION, init_db, metadata
    from study_server.storage.tables import schema_version

    engine = create_study_engine(sqlite_url(tmp_path / "old.sqlite3"))
    old = [t for name, t in metadata.tables.items() if name not in ("plays", "play_steps")]
    with engine.begin() as connection:
        metadata.create_all(connection, tables=old)
        connection.execute(schema_version.insert().values(version=old_version,
                                                          applied_at=now_iso()))
    assert "plays" not in inspect(engine).get_table_names()
    assert init_db(engine) == SCHEMA_VERSION
    assert {"plays", "play_steps"} <= set(inspect(engine).get_table_names())
    with engine.connect() as connection:
        versions = connection.scalars(select(schema_version.c.version)).all()
    assert versions == list(range(old_version, SCHEMA_VERSION + 1))
    engine.dispose()


def test_plays_run_on_postgresql(postgres_url, replay_dir, tmp_path, kit, winning):
    from sqlalchemy import text

    from study_server import create_app
    from study_server.storage.db import create_study_engine

    engine = create_study_engine(postgres_url)
    with engine.begin() as connection:  # a clean database for this test
        connection.execute(text("DROP VIEW IF EXISTS answers_export"))
        for table in ("play_steps", "plays", "stories", "answers", "comparisons", "sessions",
                      "assignment_lock", "schema_version"):
            connection.execute(text(f"DROP TABLE IF EXISTS {table} CASCADE"))
    engine.dispose()
    design = kit.write_design(tmp_path, study={"phases": ["play"]}, play=kit.NO_STEP_FLOOR)
    app = create_app({"DESIGN": design, "INSTANCE_PATH": tmp_path / "i",
                      "REPLAYS": str(replay_dir), "DATABASE_URL": postgres_url,
                      "SECRET_KEY": kit.SECRET, "RESEARCHER_TOKEN": kit.TOKEN})
    try:
        person, view = start_playing(kit, app)
        condition = condition_of(kit, app, view["play"])
        results = play_through(person, view["play"], winning[condition])
        assert results[-1]["ended"] == "home" and person.state()["state"] == "completed"
        assert send(person, view["play"], 1, "Go outside").get_json()["repeated"] is True
        assert send(person, view["play"], 2, "Move west").status_code == 409
        assert kit.rows(app, select(plays.c.state, plays.c.steps)) == [("home", len(results))]
    finally:
        app.extensions["quixote"].engine.dispose()
