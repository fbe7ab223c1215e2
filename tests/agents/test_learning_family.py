"""Learning that agrees with the optimum beyond the shipped corpus (a representative subset of
the family in ``tests/data/learning_family``; ``benchmarks/learning_family.py`` runs it all)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents.experiments.family import learning_agrees, load_family
from agents.policies import train_policy
from agents.qlearning import QLearningConfig, train_q_learning
from agents.rollout import rollout
from agents.solver import solve_exactly

FAMILY = Path(__file__).resolve().parent.parent / "data" / "learning_family"
FIXED = {"expected_outcomes": True, "optimistic": True}
"""The documented fix: examinations updated towards their mean outcome, Q started at the
story still to pay."""


@pytest.fixture(scope="module")
def family(tmp_path_factory):
    members = load_family(FAMILY / "family.toml", tmp_path_factory.mktemp("family"),
                          only=["bank first (near tie)", "moved buildings", "walls"])
    return {member.name: member.scenario for member in members}


def test_equal_values_share_the_greedy_choice_and_the_seed_fixes_it(scenario):
    # Pure greedy from a flat start: every action of a state ties. The lowest-number rule
    # would always take the first; a random share varies with the seed, reproducibly.
    mdp = scenario.story_mdp
    outside = int(mdp.next_state[0, int(np.flatnonzero(mdp.mask[0])[0]), 0])
    tried = set()
    for seed in range(8):
        config = QLearningConfig(episodes=1, step_limit=2, epsilon_start=0.0, initial_q=100.0,
                                 seed=seed)
        q, _ = train_q_learning(mdp, config)
        again, _ = train_q_learning(mdp, config)
        np.testing.assert_array_equal(q, again)
        moved = np.flatnonzero(mdp.mask[outside] & (q[outside] != 100.0))
        assert len(moved) == 1
        tried.add(int(moved[0]))
    assert len(tried) > 1


def test_the_optimistic_start_bounds_the_optimal_values(scenario):
    for mdp in (scenario.story_mdp, scenario.naive_mdp, scenario.locality_mdp):
        solution = solve_exactly(mdp)
        assert (mdp.value_bound >= solution.values - 1e-9).all()
        assert (mdp.value_bound[mdp.terminal] == 0).all()


def test_the_bank_first_near_tie(family):
    scenario = family["bank first (near tie)"]
    mdp = scenario.story_mdp
    solution = solve_exactly(mdp)
    exact = train_policy(scenario, "quixote", solver="exact")
    c1 = rollout(exact, "C1", scenario.tree, scenario.mapping)
    assert [a for a in c1.actions if a.startswith("Go inside")] == [
        "Go inside Bank", "Go inside Clinic", "Go inside Pharmacy", "Go inside House"]
    assert len(c1.steps) == 45
    # The paper's learner (random ties included) goes to the doctor's office instead.
    paper = train_policy(scenario, "quixote", QLearningConfig(seed=0))
    assert not learning_agrees(paper, solution)
    for seed in range(5):
        fixed = train_policy(scenario, "quixote", QLearningConfig(seed=seed, **FIXED))
        assert learning_agrees(fixed, solution), seed


@pytest.mark.parametrize(("member", "agent"), [("moved buildings", "quixote"),
                                               ("walls", "locality")])
def test_moved_buildings_and_walls(family, member, agent):
    scenario = family[member]
    solution = solve_exactly(scenario.mdp_for(agent))
    policy = train_policy(scenario, agent, QLearningConfig(seed=1, **FIXED))
    assert learning_agrees(policy, solution)
