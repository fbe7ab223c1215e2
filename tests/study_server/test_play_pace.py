"""Plays at no person's pace: a step sooner than the design's ``play.min_step_seconds`` after
the one before is refused (429, saying when to retry) with nothing stored, a player at a
person's pace never is, and ``quixote humans`` marks a play stored too fast (before the
floor, or under a lower one), exports it and leaves it out of the human agent."""

from __future__ import annotations

import json
import time

import pytest
from sqlalchemy import select

from agents.policies import HumanPolicy
from agents.rollout import rollout
from agents.scenario import Scenario
from quixote.cli import main
from study_server.design import DesignError, load_design, parse_design
from study_server.phases.play.storage import play_steps, plays

FLOOR = 0.2


@pytest.fixture(scope="module")
def winning() -> dict[str, list[str]]:
    """Per condition, the scripted human's actions as a client sends them (21 in C1)."""
    scenario = Scenario()
    human = HumanPolicy(scenario.story_mdp)
    bare = {"Go inside", "Go outside"}
    return {c: [" ".join(a.split()[:2]) if " ".join(a.split()[:2]) in bare else a
                for a in rollout(human, c, scenario.tree, scenario.mapping).actions]
            for c in ("C1", "C2", "C3")}


def start(kit, app):
    person = kit.Participant(app.test_client())
    person.to_comparisons()  # consent, begin: the play starts
    play_id = person.client.get("/api/play").get_json()["play"]
    condition = kit.rows(app, select(plays.c.condition).where(plays.c.id == play_id))[0][0]
    return person, play_id, condition


def send(person, play_id, number, action):
    return person.post_json(f"/api/plays/{play_id}/steps", {"step": number, "action": action})


def test_a_play_at_machine_speed_is_refused_saying_when_to_retry(make_app, kit, winning):
    floor = 1.0  # long enough that the first step surely comes sooner, on a busy machine too
    app = make_app(study={"phases": ["play"]}, play={"min_step_seconds": floor})
    person, play_id, condition = start(kit, app)
    assert person.client.get("/api/play").get_json()["min_step_seconds"] == floor
    before = kit.snapshot(app)
    answers = [send(person, play_id, number, label)  # the whole play, back to back
               for number, label in enumerate(winning[condition], start=1)]
    assert len(answers) >= 21
    assert [a.status_code for a in answers] == [429] + [409] * (len(answers) - 1)
    assert all("out of order; expected step 1" in a.get_json()["error"] for a in answers[1:])
    refusal = answers[0].get_json()
    assert refusal["status"] == 429
    assert refusal["error"].startswith("step 1 came ")
    assert "after the play started; a person takes at least 1 s a step: retry in " in \
        refusal["error"]
    assert 0 < refusal["retry_after"] <= floor
    assert answers[0].headers["Retry-After"] == "1"
    assert kit.snapshot(app) == before  # nothing stored
    time.sleep(refusal["retry_after"])
    assert send(person, play_id, 1, winning[condition][0]).status_code == 200  # as told
    too_soon = send(person, play_id, 2, winning[condition][1])
    assert too_soon.status_code == 429 and "after step 1" in too_soon.get_json()["error"]
    again = send(person, play_id, 1, winning[condition][0])  # a retry of a stored step
    assert again.status_code == 200 and again.get_json()["repeated"] is True
    assert kit.rows(app, select(plays.c.steps)) == [(1,)]


def test_a_player_at_a_persons_pace_is_never_refused(make_app, kit, winning):
    floor = 0.05
    app = make_app(study={"phases": ["play"]}, play={"min_step_seconds": floor})
    person, play_id, condition = start(kit, app)
    for number, label in enumerate(winning[condition], start=1):
        time.sleep(floor)  # after the answer to the step before, as the page waits
        response = send(person, play_id, number, label)
        assert response.status_code == 200, response.get_json()
    assert response.get_json()["ended"] == "home"
    assert person.state()["state"] == "completed"
    stored = kit.rows(app, select(play_steps.c.stored_at).order_by(play_steps.c.step))
    assert len(stored) == len(winning[condition])


@pytest.mark.parametrize("value", [-0.1, 10.5, "0.2", True, float("nan")])
def test_a_bad_floor_is_named(value):
    toml = f"min_step_seconds = {json.dumps(value) if value == value else 'nan'}"
    with pytest.raises(DesignError) as caught:
        parse_design(f"[play]\n{toml}\n", "bad.toml")
    assert "play.min_step_seconds" in str(caught.value)
    assert "expected a number of seconds from 0 (no floor) to 10" in str(caught.value)


def test_the_shipped_floor():
    assert load_design().phase_settings["play"].min_step_seconds == FLOOR
    assert parse_design("[play]\nmin_step_seconds = 0\n").phase_settings[
        "play"].min_step_seconds == 0


def test_a_play_stored_too_fast_is_marked_and_left_out_of_the_human_agent(
        tmp_path, replay_dir, kit, winning, capsys):
    from study_server import create_app

    database = tmp_path / "plays.sqlite3"
    apps = {}
    for floor in (0, 0.05):  # a play stored before the floor, and one at a person's pace
        design = kit.write_design(tmp_path, f"design-{floor}.toml", study={"phases": ["play"]},
                                  play={"min_step_seconds": floor})
        apps[floor] = (design, create_app({
            "DESIGN": design, "INSTANCE_PATH": tmp_path / "instance", "TESTING": True,
            "REPLAYS": str(replay_dir), "SECRET_KEY": kit.SECRET,
            "RESEARCHER_TOKEN": kit.TOKEN, "DATABASE_URL": f"sqlite:///{database}"}))
    played = {}
    for floor, (_, app) in apps.items():
        person, play_id, condition = start(kit, app)
        for number, label in enumerate(winning[condition], start=1):
            time.sleep(floor)
            assert send(person, play_id, number, label).status_code == 200
        played[floor] = condition
        app.extensions["quixote"].engine.dispose()
    out = tmp_path / "humans"
    design = apps[0.05][0]
    capsys.readouterr()
    assert main(["humans", "--db", f"sqlite:///{database}", "--config", str(design),
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert ("left out 1 of 2 plays as too fast for a person (a step sooner than the "
            "design's play.min_step_seconds; too_fast in plays.json)") in printed
    entries = json.loads((out / "plays.json").read_text())["plays"]
    assert sorted(e["too_fast"] for e in entries) == [False, True]  # both exported
    fast, paced = sorted(entries, key=lambda e: not e["too_fast"])
    assert fast["condition"] == played[0] and paced["condition"] == played[0.05]
    assert fast["fastest_step_seconds"] < 0.05 <= paced["fastest_step_seconds"]
    summary = json.loads((out / "summary.json").read_text())
    assert sum(entry["plays"] for entry in summary.values()) == 1

    def human_played(*extra) -> set[str]:
        assert main(["humans", "--plays", str(out), "--compare", "human-played", "--json",
                     "--resamples", "50", *extra]) == 0
        rows = json.loads(_json_part(capsys.readouterr().out))["believability"]
        return {row["condition"] for row in rows}

    capsys.readouterr()
    assert human_played() == {played[0.05]}
    assert human_played("--include-too-fast") == {played[0], played[0.05]}


def _json_part(printed: str) -> str:
    """The JSON document of the output (after any line saying what was left out)."""
    return printed[printed.index("{"):]
