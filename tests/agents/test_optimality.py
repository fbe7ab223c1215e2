"""Q-learning's greedy agent held against value iteration's (agents/optimality.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.experiments.family import learning_agrees
from agents.optimality import REMEDY, compare_with_exact
from agents.policies import TabularPolicy, train_policy
from agents.qlearning import QLearningConfig
from agents.rollout import walk
from agents.solver import solve_exactly
from quixote.cli import main


@pytest.fixture(scope="module")
def solution(scenario):
    return solve_exactly(scenario.story_mdp)


def test_value_iteration_s_own_agent_is_optimal_in_every_condition(scenario, solution):
    policy = TabularPolicy("quixote", scenario.story_mdp, solution.q_values, {})
    verdict = compare_with_exact(policy, solution)
    assert verdict.optimal
    assert [c.condition.label for c in verdict.conditions] == ["C1", "C2", "C3"]
    assert all(c.step is None and c.terminated and c.steps > 0 for c in verdict.conditions)
    assert all("equals value iteration's" in line for line in verdict.lines())
    assert verdict.to_dict()["C1"]["optimal"] is True


def test_an_undertrained_agent_is_told_where_it_leaves_the_optimum(scenario, solution):
    """After 300 episodes the greedy policy cannot be optimal; the verdict names the first
    step that is not, and every step before it is optimal."""
    policy = train_policy(scenario, "quixote", QLearningConfig(seed=0, episodes=300))
    verdict = compare_with_exact(policy, solution)
    assert not verdict.optimal
    assert verdict.lines()[-1] == f"to reach the optimum: {REMEDY}"
    assert verdict.optimal == learning_agrees(policy, solution)
    for condition in verdict.conditions:
        if condition.optimal:
            continue
        walked = list(walk(policy, condition.condition))
        if condition.step is None:  # every action optimal, but it never got home
            assert not condition.terminated
            continue
        for state, action, _, _ in walked[: condition.step - 1]:
            assert solution.is_optimal(state, int(action))
        state, action, _, _ = walked[condition.step - 1]
        assert not solution.is_optimal(state, int(action))
        assert condition.loss == pytest.approx(
            solution.values[state] - solution.q_values[state, action])
        assert condition.loss > 0 and condition.optimal_actions
        assert condition.action not in condition.optimal_actions
        assert f"at step {condition.step}: {condition.action}" in condition.describe()


def test_the_solution_is_solved_when_not_given(scenario, solution):
    policy = TabularPolicy("quixote", scenario.story_mdp, np.array(solution.q_values), {})
    assert compare_with_exact(policy).optimal


def test_quixote_train_prints_and_records_the_verdict(tmp_path, capsys):
    out = tmp_path / "policy"
    assert main(["train", "--agent", "quixote", "--episodes", "300", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    recorded = json.loads((out / "metadata.json").read_text())["optimality"]
    assert sorted(recorded) == ["C1", "C2", "C3"]
    assert f"to reach the optimum: {REMEDY}" in printed
    for label, verdict in recorded.items():
        assert (f"{label}: Q-learning's agent equals" in printed) == verdict["optimal"]


def test_the_exact_solver_s_training_prints_no_verdict(tmp_path, capsys):
    out = tmp_path / "policy"
    assert main(["train", "--agent", "quixote", "--solver", "exact", "--out", str(out)]) == 0
    assert "value iteration's" not in capsys.readouterr().out
    assert "optimality" not in json.loads((out / "metadata.json").read_text())
