"""How many stories support each branch, pruning the thin ones, and corpora the world
cannot act out."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pytest

from agents.experiments.family import load_family
from agents.policies import UnactableStoriesWarning, train_policy
from agents.rollout import rollout
from agents.scenario import Scenario
from agents.tree import TrajectoryTree
from quixote.cli import main

FAMILY = Path(__file__).resolve().parent.parent / "data" / "learning_family"


def _prefix_counts(stories):
    counts = Counter()
    for story in stories:
        for depth in range(1, len(story) + 1):
            counts[tuple(story[:depth])] += 1
    return counts


def _support_by_path(tree):
    return {tuple(tree.path(n)): tree.support[n] for n in range(1, len(tree.events))}


def test_support_counts_the_stories_through_each_node(scenario):
    stories = [s.names for s in scenario.stories]
    tree = scenario.tree
    assert tree.support[0] == len(stories) == 213
    assert _support_by_path(tree) == dict(_prefix_counts(stories))


def test_removing_an_event_keeps_the_support_of_the_stories_without_it(scenario):
    event = "Leave Clinic"
    stories = [[e for e in s.names if e != event] for s in scenario.stories]
    removed = scenario.tree.without_event(event)
    assert _support_by_path(removed) == dict(_prefix_counts(stories))


def test_pruning_drops_the_branches_told_by_fewer_stories(scenario):
    tree = scenario.tree
    assert scenario.tree.pruned(1).events == tree.events
    pruned = tree.pruned(5)
    kept = _support_by_path(pruned)
    # Independently: a prefix told by at least 5 stories that leads, through such prefixes,
    # to a whole story (no branch may stop where no story ends).
    counts = _prefix_counts([s.names for s in scenario.stories])
    whole = {tuple(s.names) for s in scenario.stories}
    thick = {path for path, count in counts.items() if count >= 5}
    expected = {path: counts[path] for path in thick
                if any(q[: len(path)] == path and q in whole for q in thick)}
    assert kept == expected and len(expected) < len(thick) < tree.n_nodes
    assert pruned.importance == tree.importance
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="min_support must be a positive whole number"):
            tree.pruned(bad)
    with pytest.raises(ValueError, match="min_support"):
        Scenario(min_support=0)


@pytest.fixture(scope="module")
def one_interleaving(tmp_path_factory):
    work = tmp_path_factory.mktemp("family")
    return {k: load_family(FAMILY / "family.toml", work, only=["one interleaving story"],
                           min_support=k)[0].scenario for k in (1, 2)}


def _buildings(played):
    return [label.split(" ", 2)[-1] for label in played.actions
            if label.startswith(("Go inside ", "Pick up "))]


def test_one_interleaving_story_licenses_interleaving_and_theft_unless_pruned(one_interleaving):
    paper, pruned = one_interleaving[1], one_interleaving[2]
    assert len(paper.stories) == 162 and paper.tree.n_nodes == 573
    assert pruned.tree_for_learning.n_nodes == 232 and pruned.tree.n_nodes == 573
    plays = {}
    for k, scenario in one_interleaving.items():
        policy = train_policy(scenario, "quixote", solver="exact")
        plays[k] = {c: rollout(policy, c, scenario.tree, scenario.mapping)
                    for c in ("C2", "C3")}
    # The paper's rule: the single story is enough to interleave, and then to steal.
    assert _buildings(plays[1]["C2"]) == ["Clinic", "Bank", "Doctor's office", "Pharmacy",
                                          "House"]
    assert "steals (Pick up strong drugs)" in plays[1]["C3"].problem
    # Pruning branches told by fewer than 2 stories: the human's order, acceptable.
    assert _buildings(plays[2]["C2"]) == ["Clinic", "Doctor's office", "Bank", "Pharmacy",
                                          "House"]
    assert plays[2]["C3"].acceptable and plays[2]["C2"].acceptable


def test_the_shipped_corpus_can_be_acted_out(scenario):
    assert scenario.unactable_edges == []


def test_buying_before_the_bank_is_named_and_training_warns(tmp_path, capsys):
    scenario = Scenario(stories_path=FAMILY / "buy_before_bank.jsonl")
    edges = scenario.unactable_edges
    assert [edge.path[-2:] for edge in edges] == [("Go To Pharmacy", "Buy Strong Drugs")]
    assert edges[0].stories == 1
    assert "'Buy Strong Drugs' can never follow 'Go To Pharmacy' in the world" in (
        edges[0].describe())
    with pytest.warns(UnactableStoriesWarning, match="1 tree edge"):
        policy = train_policy(scenario, "quixote", solver="exact")
    assert policy.metadata["unactable_edges"] == [edges[0].describe()]
    out = tmp_path / "policy"
    assert main(["train", "--agent", "quixote", "--solver", "exact", "--stories",
                 str(FAMILY / "buy_before_bank.jsonl"), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "quixote train: warning: 1 tree edge(s) cannot be acted out" in err
    assert "'Buy Strong Drugs' can never follow 'Go To Pharmacy'" in err
    assert json.loads((out / "metadata.json").read_text())["unactable_edges"]


def test_a_story_after_coming_home_cannot_be_acted_out(tmp_path):
    told = ["Leave House", "Go To Clinic", "Get Examined", "Receive Prescription",
            "Leave Clinic", "Go To Bank", "Withdraw Money", "Leave Bank", "Go To Pharmacy",
            "Buy Strong Drugs", "Leave Pharmacy", "Go Home"]
    corpus = tmp_path / "stories.jsonl"
    corpus.write_text(json.dumps({"events": told}) + "\n"
                      + json.dumps({"events": [*told, "Leave House"]}) + "\n")
    scenario = Scenario(stories_path=corpus)
    assert [edge.path[-2:] for edge in scenario.unactable_edges] == [("Go Home", "Leave House")]
    assert TrajectoryTree.from_stories([told]).n_nodes == len(told)


def test_the_events_storytellers_skip_come_from_the_corpus():
    from agents.tree import skipped_events

    stories = [("A", "E", "B"), ("A", "B"), ("E", "C"), ("C",), ("D", "F")]
    # E skipped between A and B and at the start before C; A at the start before E; D, F never.
    assert skipped_events(stories) == {"E", "A"}
    shipped = Scenario()
    assert skipped_events(s.names for s in shipped.stories) == shipped.errands.optional


def test_an_event_told_again_once_an_event_between_is_removed_is_told_once():
    from agents.tree import told_events

    tree = TrajectoryTree.from_stories([("A", "X", "A", "B"), ("A", "B"), ("A", "C")])
    without = tree.without_event("X")
    # "A, said Joe, A, B" tells A once: a second node would pay for doing A twice
    assert _support_by_path(without) == {("A",): 3, ("A", "B"): 2, ("A", "C"): 1}
    assert told_events(["A", "X", "A", "B"], {"X"}) == ["A", "B"]
    assert told_events(["A", "X", "B", "A"], {"X"}) == ["A", "B", "A"]


def test_a_story_is_acted_out_whole_only_when_it_ends_the_errand(scenario):
    from agents.feasibility import acted_out_whole

    told = ["Leave House", "Go To Clinic", "Get Examined", "Receive Prescription",
            "Leave Clinic", "Go To Bank", "Withdraw Money", "Leave Bank", "Go To Pharmacy",
            "Buy Strong Drugs", "Leave Pharmacy", "Go Home"]
    world, mapping, optional = scenario.world, scenario.mapping, scenario.errands.optional
    assert acted_out_whole(world, told, mapping, optional)
    assert not acted_out_whole(world, told[:-3], mapping, optional)  # never buys the drugs
    assert not acted_out_whole(world, [*told, "Leave House"], mapping, optional)
    assert not acted_out_whole(world, [], mapping, optional)
