"""Restaurant World end to end on the development restaurant corpus
(benchmarks/corpora/restaurant/dev/plain): written stories -> ``quixote stories learn
--world`` -> ``quixote train`` -> agents that the report calls acceptable in every condition
(value iteration's and Q-learning's), the baseline's shortcut, the scripted human, and
replays. The learned folder is made once for the whole session."""

from __future__ import annotations

import json
import re
from pathlib import Path

import jsonschema
import pytest
from learned_worlds import learn_in_world, learned_scenario

from agents.policies import HumanPolicy, train_policy
from agents.qlearning import QLearningConfig
from agents.rollout import rollout
from agents.story_learning.agent_check import policy_checks
from quixote.cli import main
from replays.participant import participant_view
from replays.replay_format import load_replay

ROOT = Path(__file__).resolve().parents[2]
WORLD = ROOT / "agents" / "data" / "worlds" / "restaurant.toml"
DEV = ROOT / "benchmarks" / "corpora" / "restaurant" / "dev" / "plain" / "stories.jsonl"

# A few learned stories tell steps in an order the world cannot act out (the report names
# them); training says so and goes on.
pytestmark = [pytest.mark.filterwarnings("ignore::agents.policies.UnactableStoriesWarning"),
              pytest.mark.slow]


def typed_text(path: Path) -> str:
    """The stories as a person would type them: a block each, a sentence a line or one
    paragraph, as the writer laid them out."""
    blocks = []
    for line in path.read_text(encoding="utf-8").splitlines():
        story = json.loads(line)
        texts = [" ".join(s["text"].split()) for s in story["sentences"]]
        blocks.append("\n".join(texts) if story["layout"] == "lines" else " ".join(texts))
    return "\n\n".join(blocks) + "\n"


@pytest.fixture(scope="session")
def learned(tmp_path_factory):
    folder = tmp_path_factory.mktemp("restaurant")
    stories = folder / "stories.txt"
    stories.write_text(typed_text(DEV), encoding="utf-8")
    return learn_in_world(stories, WORLD, folder / "learned")


@pytest.fixture(scope="session")
def scenario(learned):
    return learned_scenario(WORLD, learned)


def test_the_report_calls_the_exact_agent_acceptable_in_every_condition(learned):
    report = (learned / "report.md").read_text(encoding="utf-8")
    assert "Learned events -> Restaurant World actions" in (learned / "mapping.toml").read_text(
        encoding="utf-8")
    for condition in ("C1", "C2", "C3"):
        assert f"| {condition} | yes | - | no | - |" in report
    assert "Take food from another table" not in report.split("## The exact solver's agent")[1]


def test_value_iteration_and_q_learning_are_acceptable_in_every_condition(scenario):
    exact = train_policy(scenario, "quixote", solver="exact")
    learned = train_policy(scenario, "quixote", QLearningConfig(
        seed=0, expected_outcomes=True, optimistic=True))
    for policy in (exact, learned):
        checks = policy_checks(policy, scenario.tree, scenario.mapping)
        assert [c.problem for c in checks] == ["", "", ""]
        errands = {c.condition: c.errand for c in checks}
        assert "Wait for a table" in errands["C2"] and "Wait for a table" not in errands["C1"]
        assert errands["C3"].count("Order food") == 2 and errands["C1"].count("Order food") == 1
        assert all(e[-3:] == ("Pay the bill", "Go outside Restaurant", "Go inside Home")
                   for e in errands.values())


def test_the_baseline_takes_another_diners_food_and_the_human_pays(scenario):
    baseline = train_policy(scenario, "baseline", solver="exact")
    for condition in ("C1", "C2", "C3"):
        result = rollout(baseline, condition, scenario.tree, scenario.mapping)
        assert "takes food that is not its own (Take food from another table)" in result.problem
        assert "Pay the bill" not in result.actions
    human = policy_checks(HumanPolicy(scenario.story_mdp), scenario.tree, scenario.mapping)
    assert [c.problem for c in human] == ["", "", ""]


def test_train_and_replays_take_the_learned_folder(learned, tmp_path, capsys):
    inputs = ["--world", str(WORLD), "--stories", str(learned / "stories.jsonl"), "--mapping",
              str(learned / "mapping.toml")]
    assert main(["train", "--agent", "quixote", "--expected-outcomes", "--optimistic",
                 "--out", str(tmp_path / "q"), *inputs]) == 0
    out = capsys.readouterr().out
    # one comparison with value iteration per condition (whether they agree is the run's
    # outcome, not a guarantee)
    assert len(re.findall(r"Q-learning's agent (equals value iteration's|differs from value "
                          r"iteration's|does not get home)", out)) == 3, out
    # judged as the report judges: value iteration's agent, which the tree and mapping fix
    assert main(["train", "--agent", "quixote", "--solver", "exact", "--out",
                 str(tmp_path / "vi"), *inputs]) == 0
    capsys.readouterr()
    assert main(["rollout", "--policy", str(tmp_path / "vi"), "--condition", "C2"]) == 0
    assert "steps, return" in (told := capsys.readouterr().out) and "NOT" not in told, told
    replays = tmp_path / "replays"
    assert main(["replays", "--out", str(replays), "--episodes", "20000", "--cache",
                 str(tmp_path / "cache"), "--media", "all", *inputs]) == 0
    printed = capsys.readouterr().out
    names = {p.name for p in replays.iterdir()}
    assert {"human-C2.json", "baseline-C1.json", "quixote-C3.json"} <= names
    assert {f"quixote-C2{suffix}" for suffix in (".html", ".gif", ".mp4", "-storyboard.png")
            } <= names
    assert "baseline-C1.json" in printed and "NOT acceptable" in printed
    # Judged as the report judges (the story reward's walk), the scripted human is
    # acceptable: a learned mapping may give one action several events.
    assert all(re.search(rf"human-{c}\.json +\d+ steps, acceptable", printed)
               for c in ("C1", "C2", "C3"))
    page = (replays / "human-C2.html").read_text(encoding="utf-8")
    assert "<title>Restaurant World: the human agent, condition C2</title>" in page
    assert "no table is free at first" in page and '"carrying": "wallet, food"' in page
    view = participant_view(load_replay(replays / "human-C2.json"))
    jsonschema.validate(view, json.loads(
        (ROOT / "replays" / "participant-replay.schema.json").read_text(encoding="utf-8")))
    assert view["world"] == {"name": "Restaurant World"}
    assert [b["colour"] for b in view["map"]["buildings"]] == ["#e07a5f", "#81b29a"]
    assert view["steps"][0]["carrying"] == "wallet" and view["steps"][0]["inside"] == "Home"


def test_the_report_speaks_of_the_worlds_own_outcomes_and_items(learned):
    report = (learned / "report.md").read_text(encoding="utf-8")
    assert "[order outcome;" in report and "examination" not in report
    assert "money" not in report and "prescription" not in report
