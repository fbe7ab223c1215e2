"""Errand sequences, edit distance, the most common sequence and walking errands by
shortest paths, cross-checked against independent computations."""

from __future__ import annotations

from functools import cache

import pytest
from hypothesis import given
from hypothesis import strategies as st

from agents.errands import (
    PlayedHumanPolicy,
    edit_distance,
    errand_sequence,
    most_common_sequence,
    normalised_edit_distance,
    walk_errands,
)
from agents.policies import HumanPolicy
from agents.rollout import rollout
from agents.scenario import Scenario


def reference_distance(a, b) -> int:
    """Levenshtein by the recursive definition (memoised), independent of the loop."""
    @cache
    def d(i, j):
        if i == 0 or j == 0:
            return i + j
        return min(d(i - 1, j) + 1, d(i, j - 1) + 1, d(i - 1, j - 1) + (a[i - 1] != b[j - 1]))
    return d(len(a), len(b))


words = st.lists(st.sampled_from("abcd"), max_size=8)


@given(words, words)
def test_edit_distance_is_levenshtein(a, b):
    assert edit_distance(a, b) == reference_distance(tuple(a), tuple(b))
    assert edit_distance(a, b) == edit_distance(b, a)
    assert 0.0 <= normalised_edit_distance(a, b) <= 1.0
    assert (normalised_edit_distance(a, b) == 0.0) == (a == b)


def test_known_distances():
    assert edit_distance("kitten", "sitting") == 3
    assert normalised_edit_distance(("a", "b"), ("a",)) == 0.5
    assert normalised_edit_distance((), ()) == 0.0


def test_the_most_common_sequence_and_its_tie_break():
    assert most_common_sequence([("a",), ("b", "c"), ("b", "c")]) == ("b", "c")
    assert most_common_sequence([("b", "c"), ("a", "d"), ("z",)]) == ("z",)  # shorter
    assert most_common_sequence([("b", "c"), ("a", "d")]) == ("a", "d")  # alphabetical
    with pytest.raises(ValueError, match="no sequences given"):
        most_common_sequence([])


@pytest.fixture(scope="module")
def scenario():
    return Scenario()


def test_moves_and_actions_that_change_nothing_are_no_errands(scenario):
    world = scenario.world_map
    labels = ["Go outside House", "Move east", "Go inside", "Move west", "Move north",
              "Move north", "Move north", "Go inside Clinic", "Get examined", "Get examined"]
    assert errand_sequence(world, "C3", labels) == ("Go outside House", "Go inside Clinic",
                                                    "Get examined")
    with pytest.raises(ValueError, match="'Go inside Bank' is impossible here"):
        errand_sequence(world, "C1", ["Go outside House", "Go inside Bank"])
    with pytest.raises(ValueError, match="unknown action label 'Fly'"):
        errand_sequence(world, "C1", ["Fly"])


def test_walking_the_scripted_humans_errands_gives_its_very_actions(scenario):
    human = HumanPolicy(scenario.story_mdp)
    for condition in ("C1", "C2", "C3"):
        run = rollout(human, condition, scenario.tree, scenario.mapping)
        errands = errand_sequence(scenario.world_map, condition, run.actions)
        assert tuple(walk_errands(scenario.world_map, condition, errands)) == tuple(
            s.action for s in run.steps)


def test_an_errand_that_changes_nothing_is_refused(scenario):
    with pytest.raises(ValueError, match="errand 3: 'Withdraw money' changes nothing"):
        walk_errands(scenario.world_map, "C1", ["Go outside House", "Go inside Bank",
                                                "Withdraw money"])
    with pytest.raises(ValueError, match="is a move"):
        walk_errands(scenario.world_map, "C1", ["Move north"])


def test_the_played_agent_needs_plays_for_the_condition(scenario):
    agent = PlayedHumanPolicy(scenario.story_mdp, {"C1": ("Go outside House",)})
    with pytest.raises(ValueError, match="no plays under condition C2"):
        rollout(agent, "C2", scenario.tree, scenario.mapping)
    with pytest.raises(ValueError, match="ended before the episode did"):
        rollout(agent, "C1", scenario.tree, scenario.mapping)
