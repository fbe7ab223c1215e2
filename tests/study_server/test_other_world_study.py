"""A study of another world: the design names Restaurant World (``study.world``), the server
serves its replays and refuses those of another world, simulated participants answer, and
the analysis reads their answers. The agents are trained on the development restaurant
corpus's gold stories and the hand-made gold mapping (exact solutions, the scripted human),
and in Fast-food World on what ``quixote stories learn`` learned from stories written for
the tests."""

from __future__ import annotations

import hashlib
import json
from importlib import resources
from pathlib import Path

import pytest
from learned_worlds import learn_in_world, learned_scenario

from agents.policies import HumanPolicy, train_policy
from agents.rollout import rollout
from analysis.loading import load_answers
from analysis.tables import count_choices, table1
from quixote.cli import main
from replays.recording import replay_from_rollout
from replays.replay_format import write_replay
from study_server import create_app
from study_server.design import DesignError, load_design

ROOT = Path(__file__).resolve().parents[2]
RESTAURANT = ROOT / "agents" / "data" / "worlds" / "restaurant.toml"
FAST_FOOD = ROOT / "agents" / "data" / "worlds" / "fast_food.toml"
FAST_FOOD_STORIES = ROOT / "tests" / "agents" / "data" / "worlds" / "fast_food_stories.txt"


def _replays(folder: Path, scenario) -> Path:
    """Replays of every agent x condition of ``scenario`` in ``folder``."""
    policies = {"quixote": train_policy(scenario, "quixote", solver="exact"),
                "baseline": train_policy(scenario, "baseline", solver="exact"),
                "human": HumanPolicy(scenario.story_mdp)}
    replays = folder / "replays"
    replays.mkdir()
    entries = []
    for agent, policy in policies.items():
        for condition in ("C1", "C2", "C3"):
            run = rollout(policy, condition, scenario.tree, scenario.mapping)
            replay = replay_from_rollout(run, scenario.world_map, seed=None, policy_hash=None,
                                         created_at="2026-01-01T00:00:00Z")
            path = write_replay(replay, replays / f"{agent}-{condition}.json")
            entries.append({"agent": agent, "condition": condition, "file": path.name,
                            "sha256": hashlib.sha256(path.read_bytes()).hexdigest()})
    (replays / "manifest.json").write_text(json.dumps(
        {"format": "quixote-replay-manifest", "version": 1, "replays": entries}))
    return replays


@pytest.fixture(scope="module")
def restaurant_replays(tmp_path_factory, restaurant_scenario) -> Path:
    """Replays of every agent x condition in Restaurant World."""
    return _replays(tmp_path_factory.mktemp("restaurant"), restaurant_scenario)


@pytest.fixture(scope="module")
def fast_food_replays(tmp_path_factory) -> Path:
    """Replays in Fast-food World of the agents learned from stories written for the tests
    (``quixote stories learn --world``), judged as the report judges them."""
    folder = tmp_path_factory.mktemp("fast_food")
    learned = learn_in_world(FAST_FOOD_STORIES, FAST_FOOD, folder / "learned")
    return _replays(folder, learned_scenario(FAST_FOOD, learned))


def make(tmp_path, kit, replays, **sections):
    design = kit.write_design(tmp_path, **{**sections, "stimulus": {
        "playback_speed": kit.FAST_SPEED}})
    return create_app({"DESIGN": design, "INSTANCE_PATH": tmp_path / "instance",
                       "REPLAYS": str(replays), "SECRET_KEY": kit.SECRET,
                       "RESEARCHER_TOKEN": kit.TOKEN, "TESTING": True,
                       "NEW_SESSIONS_PER_ADDRESS": 0})


def test_the_shipped_restaurant_design_names_its_world():
    design = load_design(Path(str(resources.files("study_server") / "restaurant_study.toml")))
    assert design.world == RESTAURANT.resolve() and design.completion_code == "RESTAURANT-DONE"
    assert load_design().world is None  # the default study: Pharmacy World


def test_the_shipped_fast_food_design_names_its_world():
    design = load_design(Path(str(resources.files("study_server") / "fast_food_study.toml")))
    assert design.world == (RESTAURANT.parent / "fast_food.toml").resolve()
    assert design.completion_code == "FAST-FOOD-DONE"


def test_a_design_naming_a_bad_world_is_refused_and_one_playing_another_world_is_not(
        tmp_path, kit):
    bad = kit.write_design(tmp_path, "bad.toml", study={"world": "nowhere.toml"})
    with pytest.raises(DesignError, match=r"study.world: 'nowhere.toml' is not a world file"):
        load_design(bad)
    play = kit.write_design(tmp_path, "play.toml", study={
        "world": str(RESTAURANT), "phases": ["comparisons", "play"]})
    assert load_design(play).world == RESTAURANT.resolve()


def test_the_server_refuses_replays_of_another_world_than_the_designs(tmp_path, kit,
                                                                      restaurant_replays,
                                                                      replay_dir):
    with pytest.raises(ValueError, match=r"a replay of Restaurant World, but the design's "
                                         r"world \(study.world\) is Pharmacy World"):
        make(tmp_path, kit, restaurant_replays)
    with pytest.raises(ValueError, match=r"a replay of Pharmacy World, but the design's world"):
        make(tmp_path, kit, replay_dir, study={"world": str(RESTAURANT)})


@pytest.mark.parametrize("world", ["restaurant", "fast_food"])
def test_simulated_participants_answer_and_the_analysis_reads_them(tmp_path, kit, request,
                                                                   world):
    path, name = {"restaurant": (RESTAURANT, "Restaurant World"),
                  "fast_food": (FAST_FOOD, "Fast-food World")}[world]
    replays = request.getfixturevalue(f"{world}_replays")
    app = make(tmp_path, kit, replays, study={"world": str(path)})
    try:
        for n in range(6):
            person = kit.Participant(app.test_client(), f"?PROLIFIC_PID=diner{n}")
            person.to_comparisons()
            token = person.state()["comparison"]
            payload = person.client.get(f"/api/comparisons/{token}").get_json()
            assert {v["world"]["name"] for v in payload["replays"]} == {name}
            assert payload["replays"][0]["steps"][0]["carrying"] == "wallet"
            kit.walk(person, (("first", "second", "both")[n % 3],) * 3)
            assert person.state()["state"] == "completed"
        researcher = app.test_client()
        assert kit.log_in(researcher).status_code == 303
        answers = tmp_path / "answers.csv"
        answers.write_bytes(researcher.get("/researcher/answers.csv").data)
    finally:
        app.extensions["quixote"].engine.dispose()
    counts = table1(count_choices(load_answers(answers)))
    assert int(counts["responses"].sum()) == 18
    out = tmp_path / "analysis"
    assert main(["analyze", "--responses", str(answers), "--out", str(out)]) == 0
    assert (out / "report.md").is_file()
