"""Fixtures of the agents tests: the default scenario and policies trained at the paper's
settings (200,000 episodes; about two seconds each)."""

from __future__ import annotations

import pytest

from agents.policies import HumanPolicy, train_policy
from agents.qlearning import QLearningConfig
from agents.scenario import Scenario


@pytest.fixture(scope="session")
def scenario():
    return Scenario()


@pytest.fixture(scope="session")
def quixote_policy(scenario):
    return train_policy(scenario, "quixote", QLearningConfig(seed=0))


@pytest.fixture(scope="session")
def baseline_policy(scenario):
    return train_policy(scenario, "baseline", QLearningConfig(seed=0))


@pytest.fixture(scope="session")
def human_policy(scenario):
    return HumanPolicy(scenario.story_mdp)
