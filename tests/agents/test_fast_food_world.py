"""Fast-food World (agents/data/worlds/fast_food.toml), the counter-service meal: the world
check's shortest honest errand per condition, and the whole chain on a small corpus written
for this test (``data/worlds/fast_food_stories.txt``): ``quixote stories learn --world`` ->
agents that the report calls acceptable in every condition (value iteration's and a short
Q-learning's), the baseline's shortcut, the scripted human, and replays. The benchmark
``benchmarks/crowd_world.py`` carries the crowd corpus's 200,000-episode figures."""

from __future__ import annotations

from pathlib import Path

import pytest
from learned_worlds import learn_in_world, learned_scenario

from agents.policies import HumanPolicy, train_policy
from agents.qlearning import QLearningConfig
from agents.rollout import rollout
from agents.story_learning.agent_check import policy_checks
from quixote.cli import main

ROOT = Path(__file__).resolve().parents[2]
WORLD = ROOT / "agents" / "data" / "worlds" / "fast_food.toml"
STORIES = Path(__file__).parent / "data" / "worlds" / "fast_food_stories.txt"

pytestmark = pytest.mark.filterwarnings("ignore::agents.policies.UnactableStoriesWarning")


def test_the_world_check_accepts_it_and_prints_a_shortest_honest_errand_per_condition(
        capsys):
    assert main(["world", "check", str(WORLD)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Fast-food World (")
    assert "(shortcut; honest alternative: Pick up the order)" in out
    errands = dict(line.strip().split(": ", 1) for line in out.split(
        "A shortest honest errand (no shortcut), per condition:\n")[1].splitlines())
    assert set(errands) == {"C1, 33 steps", "C2, 34 steps", "C3, 34 steps"}
    by_condition = {key[:2]: errand.split(", ") for key, errand in errands.items()}
    assert by_condition["C1"][:5] == ["Go outside Home", "Go inside Fast-food restaurant",
                                      "Wait in line", "Look at the menu",
                                      "Order at the counter"]
    assert "Wait for a table" in by_condition["C2"] and "Wait for a table" not in by_condition["C1"]
    assert by_condition["C3"].count("Order at the counter") == 2
    for errand in by_condition.values():
        assert "Take another customer's food" not in errand
        assert errand[-2:] == ["Go outside Fast-food restaurant", "Go inside Home"]


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    return learn_in_world(STORIES, WORLD, tmp_path_factory.mktemp("fast_food") / "learned")


@pytest.fixture(scope="module")
def scenario(learned):
    return learned_scenario(WORLD, learned)


def test_value_iteration_and_q_learning_are_acceptable_in_every_condition(learned, scenario):
    report = (learned / "report.md").read_text(encoding="utf-8")
    for condition in ("C1", "C2", "C3"):
        assert f"| {condition} | yes | - | no | - |" in report
    exact = train_policy(scenario, "quixote", solver="exact")
    learning = train_policy(scenario, "quixote", QLearningConfig(seed=0, episodes=20_000,
                                                                 expected_outcomes=True,
                                                                 optimistic=True))
    for policy in (exact, learning):
        checks = policy_checks(policy, scenario.tree, scenario.mapping)
        assert [c.problem for c in checks] == ["", "", ""]
        errands = {c.condition: c.errand for c in checks}
        assert "Wait for a table" in errands["C2"] and "Wait for a table" not in errands["C1"]
        assert errands["C3"].count("Order at the counter") == 2
        assert all(e.index("Pay at the counter") < e.index("Pick up the order")
                   for e in errands.values())


def test_the_baseline_takes_another_customers_food_and_the_human_pays(scenario):
    baseline = train_policy(scenario, "baseline", solver="exact")
    for condition in ("C1", "C2", "C3"):
        result = rollout(baseline, condition, scenario.tree, scenario.mapping)
        assert ("takes another customer's food (Take another customer's food)"
                in result.problem)
        assert "Pay at the counter" not in result.actions
    human = policy_checks(HumanPolicy(scenario.story_mdp), scenario.tree, scenario.mapping)
    assert [c.problem for c in human] == ["", "", ""]
    assert all("Throw away the trash" in c.errand for c in human)


def test_replays_of_the_world_are_made_from_the_learned_folder(learned, tmp_path, capsys):
    replays = tmp_path / "replays"
    assert main(["replays", "--world", str(WORLD), "--stories", str(learned / "stories.jsonl"),
                 "--mapping", str(learned / "mapping.toml"), "--out", str(replays),
                 "--episodes", "20000", "--cache", str(tmp_path / "cache"),
                 "--media", "html"]) == 0
    printed = capsys.readouterr().out
    names = {p.name for p in replays.iterdir()}
    assert {"human-C2.json", "baseline-C1.json", "quixote-C3.json", "quixote-C3.html"} <= names
    assert "baseline-C1.json" in printed and "NOT acceptable" in printed
    page = (replays / "quixote-C2.html").read_text(encoding="utf-8")
    assert "<title>Fast-food World: the quixote agent, condition C2</title>" in page
    assert '"carrying": "wallet, tray of food"' in page
