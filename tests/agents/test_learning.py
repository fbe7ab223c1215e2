"""Q-learning and the exact solver: determinism, convergence, cross-checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix, identity
from scipy.sparse.linalg import spsolve

from agents.policies import TabularPolicy, settings_sha256, train_policy
from agents.qlearning import QLearningConfig, greedy_action, train_q_learning
from agents.rollout import rollout
from agents.scenario import Scenario
from agents.solver import solve_exactly


def test_same_seed_same_q_table(scenario):
    config = QLearningConfig(episodes=3000, seed=11)
    q1, _ = train_q_learning(scenario.story_mdp, config)
    q2, _ = train_q_learning(scenario.story_mdp, config)
    q3, _ = train_q_learning(scenario.story_mdp, QLearningConfig(episodes=3000, seed=12))
    np.testing.assert_array_equal(q1, q2)
    assert not np.array_equal(np.nan_to_num(q1), np.nan_to_num(q3))


def test_a_policy_s_settings_hash_is_the_same_wherever_its_inputs_lie(tmp_path):
    """The policy cache's key, and each replay's ``settings_hash``, hash the inputs' content:
    the same files in another folder (another clone) give the same key."""
    here = Scenario()
    files = {"map_path": here.map_path, "stories_path": here.stories_path,
             "mapping_path": here.mapping_path, "plot_graph_path": here.plot_graph_path}
    for path in files.values():
        (tmp_path / path.name).write_bytes(path.read_bytes())
    there = Scenario(**{k: tmp_path / path.name for k, path in files.items()})
    config = QLearningConfig(episodes=1000, seed=0)
    assert settings_sha256(there, "quixote", config) == settings_sha256(here, "quixote", config)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="alpha must lie in"):
        QLearningConfig(alpha=1.5)
    with pytest.raises(ValueError, match="episodes must be positive"):
        QLearningConfig(episodes=0)


def test_greedy_tie_break():
    mask = np.array([True, True, True, False])
    assert greedy_action(np.array([1.0, 2.0, 2.0 + 1e-7, 5.0]), mask) == 1
    assert greedy_action(np.array([1.0, 2.0, 2.1, 5.0]), mask) == 2


def _policy_evaluation(mdp, policy_actions):
    """V of a fixed policy by solving the linear system (I - P) V = R with scipy."""
    n = mdp.n_states
    live = ~mdp.terminal
    rows, cols, probs = [], [], []
    rewards = np.zeros(n)
    for s in np.flatnonzero(live):
        a = policy_actions[s]
        for o in range(2):
            p = mdp.probability[s, a, o]
            if p > 0:
                rows.append(s)
                cols.append(mdp.next_state[s, a, o])
                probs.append(p)
                rewards[s] += p * mdp.reward[s, a, o]
    transition = csr_matrix((probs, (rows, cols)), shape=(n, n))
    transition = transition.multiply(live[:, None]).tocsr()
    return spsolve((identity(n, format="csr") - transition).tocsc(), rewards)


@pytest.mark.parametrize("agent", ["quixote", "baseline"])
def test_value_iteration_agrees_with_a_linear_solve(scenario, agent):
    mdp = scenario.mdp_for(agent)
    solution = solve_exactly(mdp)
    actions = np.array([greedy_action(solution.q_values[s], mdp.mask[s])
                        if not mdp.terminal[s] else 0 for s in range(mdp.n_states)])
    values = _policy_evaluation(mdp, actions)
    np.testing.assert_allclose(values, solution.values, atol=1e-6)


def test_baseline_value_is_the_shortest_theft(scenario):
    # House (0,3) -> Pharmacy (5,6): 8 moves; out, 8 moves, in, pick up, out, 8 moves, in.
    solution = solve_exactly(scenario.naive_mdp)
    assert solution.values[0] == pytest.approx(10.0 - 20.0)


@pytest.mark.parametrize("condition", ["C1", "C2", "C3"])
def test_learned_quixote_acts_optimally_along_each_condition(scenario, quixote_policy,
                                                             condition):
    solution = solve_exactly(scenario.story_mdp)
    result = rollout(quixote_policy, condition, scenario.tree, scenario.mapping)
    mdp = scenario.story_mdp
    p = 0
    for step in result.steps:
        a = int(step.action)
        assert solution.is_optimal(p, a), (step.label, solution.q_values[p, a],
                                           solution.values[p])
        slot = 0 if step.examination in (None, "success") else 1
        p = mdp.next_state[p, a, slot]
    assert mdp.terminal[p]


def test_exact_and_learned_policies_give_the_same_rollouts(scenario, quixote_policy):
    exact = train_policy(scenario, "quixote", solver="exact")
    assert isinstance(exact, TabularPolicy)
    for condition in ("C1", "C2", "C3"):
        learned = rollout(quixote_policy, condition, scenario.tree, scenario.mapping)
        solved = rollout(exact, condition, scenario.tree, scenario.mapping)
        assert learned.events == solved.events
        assert len(learned.steps) == len(solved.steps)
