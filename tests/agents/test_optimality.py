"""Q-learning's greedy agent held against value iteration's (agents/optimality.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.experiments.family import learning_agrees
from agents.optimality import REMEDY, compare_with_exact
from agents.policies import TabularPolicy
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


def _worse_on_the_way(mdp, solution) -> tuple[np.ndarray, int]:
    """Value iteration's Q-table with one non-optimal action made greedy at the first state
    of its C1 rollout that has one, and that step's number."""
    optimal = TabularPolicy("quixote", mdp, solution.q_values, {})
    for step, (state, _, _, _) in enumerate(walk(optimal, "C1"), start=1):
        worse = [a for a in np.flatnonzero(mdp.mask[state])
                 if not solution.is_optimal(state, int(a))]
        if worse:
            q = np.array(solution.q_values)
            q[state, worse[0]] = np.nanmax(q[state]) + 1.0
            return q, step
    raise AssertionError("every action along the rollout is optimal")


def test_an_agent_off_the_optimum_is_told_where_it_leaves_it(scenario, solution):
    """A policy that leaves value iteration's rollout at step k: C1's verdict names step k,
    that action, the optimal ones and what it gives away; the remedy follows."""
    mdp = scenario.story_mdp
    q, step = _worse_on_the_way(mdp, solution)
    policy = TabularPolicy("quixote", mdp, q, {})
    verdict = compare_with_exact(policy, solution)
    assert not verdict.optimal
    assert verdict.lines()[-1] == f"to reach the optimum: {REMEDY}"
    assert verdict.optimal == learning_agrees(policy, solution)
    c1 = verdict.conditions[0]
    assert c1.step == step
    state, action, _, _ = list(walk(policy, "C1"))[step - 1]
    assert not solution.is_optimal(state, int(action))
    assert c1.loss == pytest.approx(solution.values[state] - solution.q_values[state, action])
    assert c1.loss > 0 and c1.optimal_actions and c1.action not in c1.optimal_actions
    assert f"at step {step}: {c1.action}" in c1.describe()


def test_the_solution_is_solved_when_not_given(scenario, solution):
    policy = TabularPolicy("quixote", scenario.story_mdp, np.array(solution.q_values), {})
    assert compare_with_exact(policy).optimal


def test_quixote_train_prints_and_records_the_verdict(tmp_path, capsys):
    """Whatever 300 episodes learn, each condition's line matches the recorded verdict, and
    the remedy is printed exactly when some condition is off the optimum."""
    out = tmp_path / "policy"
    assert main(["train", "--agent", "quixote", "--episodes", "300", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    recorded = json.loads((out / "metadata.json").read_text())["optimality"]
    assert sorted(recorded) == ["C1", "C2", "C3"]
    assert (f"to reach the optimum: {REMEDY}" in printed) == (
        not all(v["optimal"] for v in recorded.values()))
    for label, verdict in recorded.items():
        assert (f"{label}: Q-learning's agent equals" in printed) == verdict["optimal"]


def test_the_exact_solver_s_training_prints_no_verdict(tmp_path, capsys):
    out = tmp_path / "policy"
    assert main(["train", "--agent", "quixote", "--solver", "exact", "--out", str(out)]) == 0
    assert "value iteration's" not in capsys.readouterr().out
    assert "optimality" not in json.loads((out / "metadata.json").read_text())
