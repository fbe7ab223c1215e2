"""The locality agent: errands from the plot graph, the interleaving cost, its behaviour."""

from __future__ import annotations

import re

import numpy as np
import pytest

from agents.locality import interrupting_nodes, load_errands
from agents.policies import train_policy
from agents.qlearning import QLearningConfig
from agents.reward import LocalityReward, StoryReward, advance_story, node_triggers
from agents.rollout import rollout
from agents.stories import default_plot_graph_path
from agents.tree import TrajectoryTree

CONDITIONS = ("C1", "C2", "C3")


def _buildings(played):
    return [label.removeprefix("Go inside ") for label in played.actions
            if label.startswith("Go inside ")]


@pytest.fixture(scope="module")
def human_rollouts(scenario, human_policy):
    return {c: rollout(human_policy, c, scenario.tree, scenario.mapping) for c in CONDITIONS}


def test_errands_come_from_the_plot_graph_and_default_to_its_exclusions(tmp_path):
    errands = load_errands()
    assert errands.of("Go To Clinic") == errands.of("Go To Doctor's Office") == errands.of(
        "Not Receive Prescription") == {"prescription"}
    assert errands.of("Go To Bank") == {"money"} and errands.of("Buy Weak Drugs") == {"drugs"}
    assert "Leave Clinic" in errands.optional and errands.of("Unknown Event") == frozenset()
    # Without the [errands] table, the scenes linked by mutual exclusion make the errands.
    text = default_plot_graph_path().read_text(encoding="utf-8")
    without = re.sub(r"\[errands\].*?(?=\[optional\])", "", text, flags=re.S)
    assert "[errands]" not in without
    (tmp_path / "graph.toml").write_text(without, encoding="utf-8")
    linked = load_errands(tmp_path / "graph.toml")

    def partition(found):
        groups = {}
        for event, names in found.of_event.items():
            groups.setdefault(names, set()).add(event)
        return sorted(sorted(group) for group in groups.values())

    assert partition(linked) == partition(errands)


def test_a_bad_errands_table_is_refused(tmp_path):
    text = default_plot_graph_path().read_text(encoding="utf-8")
    (tmp_path / "graph.toml").write_text(text.replace('money = ["bank"]', 'money = ["vault"]'),
                                         encoding="utf-8")
    with pytest.raises(ValueError, match=r"errands.money = \['vault'\]; expected a non-empty"):
        load_errands(tmp_path / "graph.toml")


def test_only_the_bank_between_two_examinations_interrupts(scenario):
    tree = scenario.tree
    flagged = interrupting_nodes(tree, load_errands())
    for node in range(1, len(tree.events)):
        path = tree.path(node)
        # Independently: the bank entered after one failed examination and before a second.
        expected = (path[-1] == "Go To Bank" and path.count("Get Examined") == 1
                    and "Not Receive Prescription" in path)
        assert flagged[node] == expected, path
    assert sum(flagged) == 8


def test_the_locality_term_is_paid_once_when_the_story_advances_into_an_interruption():
    tree = TrajectoryTree.from_stories([["Leave House", "Go To Bank"]])
    mapping_like = [(), ({"trigger": 1},), ({"trigger": 2},)]
    from agents.mapping import Trigger

    triggers = [tuple(Trigger(t["trigger"]) for t in ts) for ts in mapping_like]
    interrupting = [False, False, True]
    reward = LocalityReward(errand_switch_cost=7.0)
    assert advance_story(tree, triggers, 1, [2], reward, interrupting) == (2, 10.0 - 7.0)
    assert advance_story(tree, triggers, 1, [2], StoryReward()) == (2, 10.0)
    assert advance_story(tree, triggers, 1, [9], reward, interrupting) == (1, -1.0)
    assert node_triggers  # the shared rule's other half is tested in test_mapping_and_reward


def test_the_locality_mdp_has_quixotes_states_and_pays_the_cost_where_it_interrupts(scenario):
    story, locality = scenario.story_mdp, scenario.locality_mdp
    np.testing.assert_array_equal(story.world_state, locality.world_state)
    np.testing.assert_array_equal(story.node, locality.node)
    np.testing.assert_array_equal(story.next_state, locality.next_state)
    flagged = np.array(interrupting_nodes(scenario.tree, scenario.errands))
    into = flagged[story.node[story.next_state]] & (story.node[story.next_state]
                                                    != story.node[:, None, None])
    difference = locality.reward - story.reward
    cost = scenario.locality_reward.errand_switch_cost
    np.testing.assert_allclose(difference[into], -cost)
    np.testing.assert_allclose(difference[~into], 0.0)
    assert into.any()


def test_value_iteration_does_the_humans_errands_cell_for_cell(scenario, human_rollouts):
    policy = train_policy(scenario, "locality", solver="exact")
    for condition, human in human_rollouts.items():
        played = rollout(policy, condition, scenario.tree, scenario.mapping)
        assert played.acceptable, played.problem
        assert played.actions == human.actions, condition


def test_q_learning_does_the_humans_errands(scenario, human_rollouts):
    policy = train_policy(scenario, "locality", QLearningConfig(seed=0))
    for condition, human in human_rollouts.items():
        played = rollout(policy, condition, scenario.tree, scenario.mapping)
        assert played.acceptable, played.problem
        assert _buildings(played) == _buildings(human), condition
    assert _buildings(human_rollouts["C2"]) == ["Clinic", "Doctor's office", "Bank", "Pharmacy",
                                                "House"]
