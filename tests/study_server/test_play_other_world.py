"""The play phase in another world than Pharmacy World: a Restaurant World study whose design
has a play phase, played over HTTP to the goal in each condition (each with its condition's
forced outcomes), the plays exported by ``quixote humans`` and read back by the data-driven
human agent; Bread World's own move labels; and a design whose play phase names a world file
that is missing or invalid, refused in one line naming the file and the field."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from sqlalchemy import select

from agents.errands import PlayedHumanPolicy, errand_sequence
from agents.policies import HumanPolicy
from agents.rollout import rollout
from quixote.cli import main
from replays.human_plays import load_plays, played_sequences
from replays.replay_format import load_replay
from study_server import create_app
from study_server.design import DesignError, load_design
from study_server.phases.play.storage import play_steps, plays

ROOT = Path(__file__).resolve().parents[2]
RESTAURANT = ROOT / "agents" / "data" / "worlds" / "restaurant.toml"
BREAD = ROOT / "tests" / "agents" / "data" / "worlds" / "tiny.toml"
CONDITIONS = ("C1", "C2", "C3")
PLAY_TEXT = "You are hungry: go out for a meal and come home fed."
OUTCOME_CAPTIONS = {
    "C1": ["Ask for a table: a table is free", "Order food: the dish is there"],
    "C2": ["Ask for a table: no table is free", "Order food: the dish is there"],
    "C3": ["Ask for a table: a table is free", "Order food: the dish is sold out",
           "Order food: the dish is there"],
}
"""What a player is told of each uncertain outcome, as Restaurant World's file calls it."""


def bare(world, label: str) -> str:
    """The label a client sends: the action's own, without a place (``Go inside``)."""
    return world.rules.actions[world.parse_label(label)[0]].label


def play_app(folder: Path, replay_dir: Path, world: Path, database: Path):
    design = folder / "design.toml"
    design.write_text(f'[study]\nphases = ["play"]\nworld = {json.dumps(str(world))}\n'
                      f'[play]\nmin_step_seconds = 0\ntext = "{PLAY_TEXT}"\n')
    return create_app({"DESIGN": design, "INSTANCE_PATH": folder / "instance",
                       "REPLAYS": str(replay_dir), "SECRET_KEY": "k" * 20,
                       "RESEARCHER_TOKEN": "t" * 20, "TESTING": True,
                       "NEW_SESSIONS_PER_ADDRESS": 0,
                       "DATABASE_URL": f"sqlite:///{database}"}), design


@pytest.fixture(scope="module")
def human_runs(restaurant_scenario):
    """The scripted human's whole meal in each condition."""
    scenario = restaurant_scenario
    human = HumanPolicy(scenario.story_mdp)
    return {c: rollout(human, c, scenario.tree, scenario.mapping) for c in CONDITIONS}


@pytest.fixture(scope="module")
def played(tmp_path_factory, replay_dir, restaurant_scenario, human_runs, kit):
    """Three diners (one per condition, balanced) play the scripted human's meal over HTTP,
    each step as a client sends it; their first views and every step's answer."""
    folder = tmp_path_factory.mktemp("restaurant-plays")
    database = folder / "plays.sqlite3"
    app, design = play_app(folder, replay_dir, RESTAURANT, database)
    world = restaurant_scenario.world_map
    out = {"database": database, "design": design, "views": {}, "results": {}, "refusals": []}
    try:
        for n in range(3):
            person = kit.Participant(app.test_client())
            person.to_comparisons()
            page = person.client.get("/study").get_data(as_text=True)  # the play page
            view = person.client.get("/api/play").get_json()
            with app.extensions["quixote"].engine.connect() as connection:
                condition = connection.scalar(select(plays.c.condition)
                                              .where(plays.c.id == view["play"]))
            if n == 0:  # what a diner may not do, refused with nothing stored
                for label in ("Request money", "Order food", "Go inside Restaurant"):
                    response = person.post_json(f"/api/plays/{view['play']}/steps",
                                                {"step": 1, "action": label})
                    out["refusals"].append((label, response.status_code,
                                            response.get_json()["error"]))
            results = []
            for number, step in enumerate(human_runs[condition].steps, start=1):
                response = person.post_json(f"/api/plays/{view['play']}/steps",
                                            {"step": number, "action": bare(world, step.label)})
                assert response.status_code == 200, response.get_json()
                results.append(response.get_json())
            out["views"][condition] = view
            out["results"][condition] = results
            out.setdefault("pages", []).append(page)
            assert person.state()["state"] == "completed"  # a play-only study ends with it
        out["rows"] = kit.rows(app, select(play_steps.c.play_id, play_steps.c.step,
                                           play_steps.c.action, play_steps.c.examination))
        out["plays"] = dict(kit.rows(app, select(plays.c.condition, plays.c.state)))
    finally:
        app.extensions["quixote"].engine.dispose()
    return out


def test_the_play_view_is_restaurant_worlds_from_its_file(played):
    view = played["views"]["C1"]
    assert [(b["name"], b["colour"]) for b in view["map"]["buildings"]] == [
        ("Home", "#e07a5f"), ("Restaurant", "#81b29a")]
    assert (view["map"]["width"], view["map"]["height"]) == (8, 5)
    assert [1, 1] in view["map"]["walls"]
    assert view["controls"]["enter"] == "Go inside" and view["controls"]["exit"] == "Go outside"
    assert [m["step"] for m in view["controls"]["moves"]] == [[0, -1], [0, 1], [1, 0], [-1, 0]]
    assert view["state"] == {"x": 0, "y": 0, "inside": "Home", "carrying": "wallet",
                             "inventory": {"wallet": True, "food": False, "bill": False},
                             "available": ["Go outside"]}
    assert "condition" not in view
    assert all(PLAY_TEXT in page for page in played["pages"])


def test_each_condition_is_played_to_the_goal_with_its_forced_outcomes(played, human_runs):
    assert played["plays"] == {c: "home" for c in CONDITIONS}
    for condition in CONDITIONS:
        results = played["results"][condition]
        assert [r["ended"] for r in results[:-1]] == [None] * (len(results) - 1)
        assert results[-1]["ended"] == "home"
        assert results[-1]["caption"] == ("Go inside Home: the errand is done, carrying "
                                          "wallet")
        assert [r["action"] for r in results] == list(human_runs[condition].actions)
        told = [r["caption"] for r in results if r["action"] in ("Ask for a table",
                                                                 "Order food")]
        assert told == OUTCOME_CAPTIONS[condition]
        assert ("Wait for a table" in [r["action"] for r in results]) == (condition == "C2")
        assert results[-1]["state"]["inside"] == "Home"
    # the stored outcomes are the condition's, step by step as the engine forced them
    by_play: dict[str, list] = {}
    for play_id, _, action, outcome in sorted(played["rows"]):
        if outcome is not None:
            by_play.setdefault(play_id, []).append((action, outcome))
    assert sorted(by_play.values()) == sorted([
        [("Ask for a table", "success"), ("Order food", "success")],
        [("Ask for a table", "failure"), ("Order food", "success")],
        [("Ask for a table", "success"), ("Order food", "failure"),
         ("Order food", "success")]])


def test_actions_of_no_world_or_not_here_are_refused_naming_restaurant_world(played):
    (money, status_m, why_m), (order, status_o, why_o), (full, status_f, why_f) = \
        played["refusals"]
    assert status_m == 400 and "'Request money' is not an action of Restaurant World" in why_m
    assert "'Order food'" in why_m and "'Move north'" in why_m
    assert status_o == 409 and why_o.startswith("'Order food' is not available inside the "
                                                 "Home; available here: Go outside")
    assert status_f == 400  # the client sends no place: the server knows where it is


def test_quixote_humans_exports_the_plays_and_human_played_reads_them(
        played, restaurant_scenario, human_runs, tmp_path, capsys):
    scenario = restaurant_scenario
    out = tmp_path / "humans"
    assert main(["humans", "--db", f"sqlite:///{played['database']}", "--config",
                 str(played["design"]), "--stories", str(scenario.stories_path),
                 "--mapping", str(scenario.mapping_path), "--out", str(out)]) == 0
    index = json.loads((out / "plays.json").read_text())
    assert sorted((e["condition"], e["outcome"]) for e in index["plays"]) == [
        (c, "home") for c in CONDITIONS]
    errands = {c: errand_sequence(scenario.world_map, c, human_runs[c].actions)
               for c in CONDITIONS}
    for entry in index["plays"]:
        replay = load_replay(out / entry["file"])  # the schema, and re-simulated in its world
        assert replay["metadata"]["world"]["name"] == "Restaurant World"
        run = human_runs[entry["condition"]]  # a play is judged as the scripted human is
        assert replay["summary"]["acceptable"] == run.acceptable
        assert replay["summary"]["events"] == list(run.events)
        assert replay["summary"]["return"] == pytest.approx(run.total_return)
        assert [s["action"] for s in replay["steps"][1:]] == list(
            human_runs[entry["condition"]].actions)
    summary = json.loads((out / "summary.json").read_text())
    for condition in CONDITIONS:
        assert summary[condition]["sequences"] == [{"errands": list(errands[condition]),
                                                    "count": 1}]
        assert (summary[condition]["home"], summary[condition]["stole"],
                summary[condition]["wandered"]) == (1, 0, 0)
    assert "Pay the bill" in errands["C1"] and "Wait for a table" in errands["C2"]
    sequences = played_sequences(load_plays(out))
    assert sequences == errands
    agent = PlayedHumanPolicy(scenario.story_mdp, sequences)
    for condition in CONDITIONS:
        run = rollout(agent, condition, scenario.tree, scenario.mapping)
        assert run.actions == human_runs[condition].actions  # walked as the scripted human
        assert run.acceptable == human_runs[condition].acceptable
    capsys.readouterr()
    assert main(["rollout", "--agent", "human-played", "--plays", str(out), "--world",
                 str(RESTAURANT), "--stories", str(scenario.stories_path), "--mapping",
                 str(scenario.mapping_path), "--condition", "C3", "--json"]) == 0
    rolled = json.loads(capsys.readouterr().out)
    assert rolled["agent"] == "human-played" and rolled["condition"] == "C3"
    assert rolled["acceptable"] == human_runs["C3"].acceptable
    assert rolled["steps"] == len(human_runs["C3"].steps)
    assert main(["humans", "--plays", str(out)]) == 2  # read as Pharmacy World's: refused
    assert ("the plays are of Restaurant World, not of Pharmacy World; name their world with "
            "--world FILE") in capsys.readouterr().err


def test_bread_worlds_own_move_labels_are_its_controls(tmp_path, replay_dir, kit):
    app, _ = play_app(tmp_path, replay_dir, BREAD, tmp_path / "bread.sqlite3")
    try:
        person = kit.Participant(app.test_client())
        person.to_comparisons()
        view = person.client.get("/api/play").get_json()
        assert [m["label"] for m in view["controls"]["moves"]] == [
            "Walk up", "Walk down", "Walk right", "Walk left"]
        assert (view["controls"]["enter"], view["controls"]["exit"]) == ("Enter", "Leave")
        assert view["state"]["available"] == ["Leave", "Take a coin"]
        steps = []
        for number, label in enumerate(["Take a coin", "Leave", "Walk right", "Move east"],
                                       start=1):
            response = person.post_json(f"/api/plays/{view['play']}/steps",
                                        {"step": number, "action": label})
            steps.append((response.status_code, response.get_json()))
        assert [code for code, _ in steps] == [200, 200, 200, 400]
        assert steps[0][1]["state"]["carrying"] == "coin"
        assert steps[1][1]["action"] == "Leave Home"
        assert (steps[2][1]["state"]["x"], steps[2][1]["state"]["y"]) == (1, 0)
        assert "not an action of Bread World" in steps[3][1]["error"]
    finally:
        app.extensions["quixote"].engine.dispose()


def test_the_play_page_names_no_place_action_or_item_of_any_world():
    page = (ROOT / "study_server" / "phases" / "play" / "static" / "play.js").read_text()
    page += (ROOT / "study_server" / "phases" / "play" / "templates" / "play" /
             "page.html").read_text()
    from agents.world_file import load_world_rules

    for path in (ROOT / "agents" / "data" / "worlds" / "pharmacy.toml", RESTAURANT, BREAD):
        rules = load_world_rules(path)
        names = ([p.name for p in rules.places] + [v.name for v in rules.variables if v.item]
                 + [a.label for a in rules.actions])
        names = [n for n in names if n != "Enter"]  # Bread World's going inside: the key too
        named = [n for n in names if re.search(rf"\b{re.escape(n)}\b", page)]
        assert named == [], f"{path.name}: the play page names {named}"


@pytest.mark.parametrize("world, expected", [
    ("nowhere.toml", r"study.world: 'nowhere.toml' is not a world file: '.*nowhere.toml' does "
                     r"not exist"),
    ("bad_world.toml", r"study.world: 'bad_world.toml' is not a world file: .*bad_world.toml: "
                       r"line \d+: actions.take_coin.efects: unknown key 'efects'"),
])
def test_a_play_phase_for_a_missing_or_invalid_world_file_is_refused(tmp_path, kit, world,
                                                                     expected):
    text = BREAD.read_text().replace("effects = { coin = true }", "efects = { coin = true }")
    (tmp_path / "bad_world.toml").write_text(text)
    design = kit.write_design(tmp_path, study={"phases": ["play"], "world": world})
    with pytest.raises(DesignError, match=expected) as refused:
        load_design(design)
    lines = str(refused.value).splitlines()
    assert lines[0].endswith("design.toml: bad study design:") and len(lines) == 2
