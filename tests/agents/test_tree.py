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


def _reinserted(tree: TrajectoryTree, removed) -> TrajectoryTree:
    """The definition of a removal: every root-to-leaf path, in tree order, inserted again
    without the removed nodes; each node's support added to its image's."""
    out = TrajectoryTree(importance=dict(tree.importance), support=[tree.support[0]])
    image = {0: 0}
    for path in tree.node_paths():
        node = 0
        for n in path:
            if not removed(n):
                node = out.child(node, tree.events[n]) or out.add_child(node, tree.events[n])
            image.setdefault(n, node)
    for n in range(1, len(tree.events)):
        if not removed(n):
            out.support[image[n]] += tree.support[n]
    return out


def test_removing_events_one_after_another_is_reinserting_the_paths():
    # Removing A merges A's children x with the root's x (their supports add up), and the
    # merged tree's numbers follow the first path through each node: the next removal,
    # even of an event not in the tree, numbers it again in tree order.
    stories = [("A", "x", "y"), ("A", "z"), ("x", "w"), ("B", "A", "z"), ("x", "y", "A")]
    tree = TrajectoryTree.from_stories(stories)
    for event in ("A", "C", "B", "y", "x"):
        expected = _reinserted(tree, lambda n, t=tree, e=event: t.events[n] == e)
        tree = tree.without_event(event)
        assert (tree.events, tree.parents, tree.children, tree.support) == (
            expected.events, expected.parents, expected.children, expected.support)
    assert tree.events == [None, "w", "z"] and tree.support == [5, 1, 2]
    full = TrajectoryTree.from_stories(stories)
    merged, expected = full.without_nodes([1, 4]), _reinserted(full, lambda n: n in (1, 4))
    assert (merged.events, merged.parents, merged.support) == (
        expected.events, expected.parents, expected.support) and merged.n_nodes == 7
