"""Bread World, a tiny third world (tests/agents/data/worlds/tiny.toml), through the whole
chain: nothing the project does depends on Pharmacy World. Trained end to end by value
iteration (what the method guarantees, not one seed of Q-learning); ``--world FILE`` on
every command that takes the world."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from agents.env import PharmacyWorldEnv, register_environment
from agents.mapping import TriggerCodes
from agents.policies import HumanPolicy, train_policy
from agents.rollout import rollout
from agents.scenario import Scenario
from agents.world_file import load_world
from quixote.cli import main

DATA = Path(__file__).parent / "data" / "worlds"
TINY = DATA / "tiny.toml"
STORIES = DATA / "tiny_stories.jsonl"
MAPPING = DATA / "tiny_mapping.toml"
INPUTS = ["--world", str(TINY), "--stories", str(STORIES), "--mapping", str(MAPPING)]


@pytest.fixture(scope="module")
def scenario():
    return Scenario(world_path=TINY, stories_path=STORIES, mapping_path=MAPPING)


def errands(result, world) -> list[str]:
    return [step.label for step in result.steps if step.action not in world.move_steps]


def test_bread_world_is_its_own_world():
    world = load_world(TINY)
    assert world.name == "Bread World" and world.n_actions == 11 and world.n_places == 3
    assert [m.name for m in world.action_type][:6] == ["WALK_UP", "WALK_DOWN", "WALK_RIGHT",
                                                       "WALK_LEFT", "ENTER", "LEAVE"]
    assert world.state_type._fields == ("x", "y", "inside", "coin", "bread", "asked_baker",
                                        "fresh_promised")
    assert world.inventory_text(world.initial_state()) == "nothing"
    assert world.event_words()["Enter Home"][-2:] == ("go home", "come home")


def test_the_environment_runs_bread_world():
    check_env(gym.make(register_environment(), world=str(TINY)).unwrapped)
    env = PharmacyWorldEnv(str(TINY))
    obs, info = env.reset(seed=3)
    assert env.action_space.n == 11 and obs.tolist() == [0, 0, 1, 0, 0, 0, 0]
    assert np.flatnonzero(info["action_mask"]).tolist() == [5, 6]  # leave, take a coin
    env = gym.make(register_environment(), world=str(TINY), condition="C3").unwrapped
    env.reset(seed=0)
    for action in [6, 5, 2, 2, 2, 2, 4, 7]:  # coin, out, east x4, in, ask
        *_, info = env.step(action)
    assert info["examination"] == "failure" and info["action_label"] == "Ask for fresh bread"


def test_value_iteration_trains_every_agent_of_bread_world(scenario):
    world = scenario.world_map
    assert scenario.mapping.codes == TriggerCodes(4, 11)
    assert scenario.unactable_edges == []
    quixote = train_policy(scenario, "quixote", solver="exact")
    fresh = ["Take a coin", "Leave Home", "Enter Bakery", "Ask for fresh bread",
             "Buy fresh bread", "Leave Bakery", "Enter Home"]
    stale = ["Take a coin", "Leave Home", "Enter Bakery", "Ask for fresh bread",
             "Leave Bakery", "Enter Stall", "Buy stale bread", "Leave Stall", "Enter Home"]
    for condition, expected in (("C1", fresh), ("C2", stale), ("C3", stale)):
        result = rollout(quixote, condition, scenario.tree, scenario.mapping)
        assert result.acceptable, result.problem
        assert errands(result, world) == expected
        human = rollout(HumanPolicy(scenario.story_mdp), condition, scenario.tree,
                        scenario.mapping)
        assert human.acceptable and errands(human, world) == expected
    baseline = train_policy(scenario, "baseline", solver="exact")
    for condition in ("C1", "C2", "C3"):
        result = rollout(baseline, condition, scenario.tree, scenario.mapping)
        assert not result.acceptable
        assert result.problem == "step 7: grabs unpaid bread (Grab fresh bread)"


def test_the_shipped_mapping_is_refused_for_another_world():
    with pytest.raises(ValueError, match="the shipped mapping is Pharmacy World's; give this "
                                         "world's stories and mapping"):
        _ = Scenario(world_path=TINY).mapping


def test_world_and_tree_take_the_world(capsys):
    assert main(["world", "--world", str(TINY)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Bread World, 5 x 3") and "Bakery           Leave Bakery, Ask for " \
                                                      "fresh bread" in out
    assert main(["tree", "--json", *INPUTS]) == 0
    assert json.loads(capsys.readouterr().out)["nodes"] == 14
    assert main(["tree", "--world", str(TINY), "--stories", str(STORIES)]) == 2
    assert "give --mapping FILE too" in capsys.readouterr().err


def test_train_and_rollout_take_the_world(tmp_path, capsys):
    out = tmp_path / "quixote"
    assert main(["train", "--agent", "quixote", "--solver", "exact", "--out", str(out),
                 *INPUTS]) == 0
    metadata = json.loads((out / "metadata.json").read_text())
    assert Path(metadata["scenario"]["world"]["path"]) == TINY.resolve()
    capsys.readouterr()
    assert main(["rollout", "--policy", str(out), "--condition", "C3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["acceptable"] and "Buy stale bread" in result["actions"]
    assert main(["rollout", "--agent", "human", "--condition", "C1", *INPUTS]) == 0
    assert capsys.readouterr().out.startswith(
        "human in C1 (the baker has fresh bread): 15 steps")
    assert main(["rollout", "--policy", str(out), "--condition", "C1", "--world",
                 str(TINY)]) == 2
    assert "--world cannot change a trained policy" in capsys.readouterr().err


def test_replays_take_the_world(tmp_path, capsys):
    from replays.replay_format import InvalidReplayError, load_replay, replay_bytes

    out = tmp_path / "replays"
    assert main(["replays", "--out", str(out), "--episodes", "20000", "--cache",
                 str(tmp_path / "cache"), "--media", "none", *INPUTS]) == 0
    printed = capsys.readouterr().out
    assert len(list(out.glob("*-C?.json"))) == 12
    assert "human-C2.json       21 steps, acceptable" in printed  # scripted: no seed decides
    assert "baseline-C1.json    13 steps, NOT acceptable" in printed  # the shortcut, far ahead
    replay = load_replay(out / "human-C2.json")
    assert replay["metadata"]["world"]["name"] == "Bread World"
    assert replay["steps"][-1]["inventory"] == {"coin": False, "bread": "stale"}
    assert replay["steps"][-1]["state"] == {"asked_baker": True, "fresh_promised": False}
    tampered = json.loads(replay_bytes(replay))
    tampered["steps"][8]["examination"] = "success"
    (tmp_path / "bad.json").write_text(json.dumps(tampered))
    with pytest.raises(InvalidReplayError, match="step 8, field 'examination': examination "
                                                 "'success', but condition C2 forces 'failure'"):
        load_replay(tmp_path / "bad.json")
    assert main(["replays", "--show", str(out / "human-C2.json")]) == 0
    shown = capsys.readouterr().out
    assert "(Bread World: the baker has none the first time asked)" in shown
    assert "Ask for fresh bread: the baker has none left" in shown and "stale bread" in shown
    rendered = tmp_path / "rendered"
    assert main(["replays", "--render", str(out / "human-C2.json"), "--out", str(rendered),
                 "--media", "gif,storyboard"]) == 0
    assert sorted(p.name for p in rendered.iterdir()) == [
        "human-C2-storyboard.png", "human-C2.gif"]
