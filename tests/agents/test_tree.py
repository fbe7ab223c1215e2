"""The trajectory tree, built exactly as the paper says."""

from __future__ import annotations

import json

import pytest

from agents.stories import load_corpus
from agents.tree import TrajectoryTree, event_importance


def test_tree_of_a_small_corpus():
    tree = TrajectoryTree.from_stories([("A", "B", "C"), ("A", "B", "D"), ("A", "C"), ("B",)])
    assert tree.n_nodes == 6  # A, A>B, A>B>C, A>B>D, A>C, B
    a = tree.child(0, "A")
    assert tree.path(tree.child(tree.child(a, "B"), "D")) == ["A", "B", "D"]
    assert tree.child(a, "D") is None
    assert tree.is_story(["A", "C"]) and not tree.is_story(["A", "B"])
    assert tree.importance == {"A": 0.75, "B": 0.75, "C": 0.5, "D": 0.25}
    assert [tree.path(n) for n in tree.leaves()] == [["A", "B", "C"], ["A", "B", "D"],
                                                     ["A", "C"], ["B"]]


def test_every_story_is_a_root_to_leaf_path_of_the_shipped_tree():
    stories = load_corpus()
    tree = TrajectoryTree.from_stories([s.names for s in stories])
    assert tree.n_nodes == 764
    assert all(tree.follow(s.names) is not None for s in stories)
    leaves = {tuple(tree.path(n)) for n in tree.leaves()}
    assert leaves <= {s.names for s in stories}


def test_importance_counts_a_repeated_event_once():
    assert event_importance([("Get Examined", "Get Examined"), ("Go Home",)]) == {
        "Get Examined": 0.5, "Go Home": 0.5}
    with pytest.raises(ValueError, match="at least one story"):
        event_importance([])


def test_exports():
    tree = TrajectoryTree.from_stories([("Leave House", "Go To Doctor's Office")])
    data = json.loads(tree.to_json())
    assert data["root"]["children"][0]["children"][0]["event"] == "Go To Doctor's Office"
    dot = tree.to_dot()
    assert dot.startswith("digraph") and 'n2 [label="Go To Doctor\'s Office"]' in dot
    assert "n1 -> n2;" in dot
