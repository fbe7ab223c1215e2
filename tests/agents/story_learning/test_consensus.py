"""Consensus clustering (``--clustering consensus``) on the shipped free-text corpus, with the
real spaCy model: the agreement it clusters is checked against the grid's own clusterings
made one by one through the public path."""

from __future__ import annotations

import itertools
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from agents.story_learning.clustering import cluster_events, sentence_space
from agents.story_learning.clustering_config import CONSENSUS, ClusteringConfig, consensus
from agents.story_learning.consensus import agreement, settings
from agents.story_learning.evaluation import evaluate_files
from agents.story_learning.parsing import load_parser
from agents.story_learning.reading import read_stories
from quixote.cli import main

ROOT = Path(__file__).parents[3]
STORIES = ROOT / "agents" / "data" / "pharmacy_world_stories.txt"
GOLD = ROOT / "tests" / "agents" / "story_learning" / "data" / "pharmacy_world_gold.txt"
# No sentence encoder here: the grid varies the parse's weight and the cut.
BASE = ClusteringConfig(sentence_weight=0.0)
GRID = (("verb_object_weight", (0.5, 1.0)), ("threshold", (0.75, 0.85)))


@pytest.fixture(scope="module")
def corpus_and_space():
    corpus = read_stories(STORIES)
    return corpus, sentence_space(corpus, BASE, load_parser("spacy"))


def partition(clustering) -> set[frozenset[str]]:
    return {frozenset(s.id for s in event.sentences) for event in clustering.events}


def test_the_grid_is_every_combination_of_its_values():
    grid = settings(consensus())
    assert len(grid) == 4 * 2 * 3 * 6 == 144
    keys = [key for key, _ in CONSENSUS["consensus"]]
    combos = {tuple(getattr(s, k) for k in keys) for s in grid}
    assert combos == set(itertools.product(*(v for _, v in CONSENSUS["consensus"])))
    # the constants the grid leaves alone are the shipped ones, and no setting is a grid
    assert {(s.same_story_penalty, s.contrast_penalty, s.consensus) for s in grid} == {
        (ClusteringConfig().same_story_penalty, ClusteringConfig().contrast_penalty, ())}


def test_agreement_is_the_share_of_settings_that_put_two_sentences_in_one_event(
        corpus_and_space):
    corpus, space = corpus_and_space
    config = replace(BASE, consensus=GRID)
    shares = agreement(space, config)
    # Independently: each setting clustered by the public path, its events read back.
    first = {int(p): i for i, p in reversed(list(enumerate(space.point_of)))}
    sentence_ids = [space.sentences[first[p]].id for p in range(len(space.weights))]
    expected = np.zeros_like(shares)
    for setting in settings(config):
        event_of = {s.id: k for k, e in enumerate(cluster_events(corpus, setting,
                                                                 space=space).events)
                    for s in e.sentences}
        events = np.array([event_of.get(i, -1) for i in sentence_ids])
        expected += (events[:, None] == events[None, :]) & (events[:, None] >= 0)
    expected /= len(settings(config))
    # The public path also leaves out of its events a sentence with no content word.
    compared = np.array([bool(space.features[first[p]].lemmas or space.features[first[p]].verb)
                         for p in range(len(space.weights))])
    assert compared.mean() > 0.95
    assert np.allclose(shares[np.ix_(compared, compared)], expected[np.ix_(compared, compared)])
    assert set(np.unique(shares)) <= {0.0, 0.25, 0.5, 0.75, 1.0}
    assert np.mean((shares > 0) & (shares < 1)) > 0  # the settings do disagree somewhere


def test_a_grid_of_one_setting_gives_that_settings_events(corpus_and_space):
    corpus, space = corpus_and_space
    # without the story constraint, which could refuse the same merges made in another order
    plain = replace(BASE, max_shared_stories=1.0, threshold=0.85)
    one = replace(plain, consensus=(("threshold", (0.85,)),))
    assert partition(cluster_events(corpus, one, space=space)) == partition(
        cluster_events(corpus, plain, space=space))


def test_the_consensus_is_not_any_one_setting(corpus_and_space):
    corpus, space = corpus_and_space
    agreed = partition(cluster_events(corpus, replace(BASE, consensus=GRID), space=space))
    assert agreed
    for setting in settings(replace(BASE, consensus=GRID)):
        assert agreed != partition(cluster_events(corpus, setting, space=space))


def test_past_max_points_a_sample_is_agreed_on_and_the_rest_joins_it(corpus_and_space):
    corpus, space = corpus_and_space
    config = replace(BASE, consensus=GRID, max_points=120)
    clustering = cluster_events(corpus, config, space=space)
    placed = [s.id for e in clustering.events for s in e.sentences]
    discarded = [d.sentence.id for d in clustering.discarded]
    assert len(clustering.events) >= 8
    assert sorted(placed + discarded) == sorted(s.id for s in corpus.sentences())


@pytest.mark.parametrize("field, value, message", [
    ("consensus", (("min_event_size", (3, 4)),), "cannot be varied"),
    ("consensus", (("threshold", ()),), "no values for 'threshold'"),
    ("consensus_cut", 0.0, "consensus_cut must be in"),
    ("consensus", (("sentence_weight", (-1.0,)),), None),
])
def test_bad_grids_are_refused(field, value, message):
    with pytest.raises(ValueError, match=message):
        settings(ClusteringConfig(**{field: value}))


def test_the_configurations_by_name_are_the_shipped_ones():
    from agents.story_learning.clustering_names import (
        CLUSTERINGS,
        DESCRIPTIONS,
        named_clustering,
    )

    base = ClusteringConfig(min_event_size=3)
    assert named_clustering("one-cut", base) == base
    assert named_clustering("consensus", base) == consensus(base)
    assert set(DESCRIPTIONS) == set(CLUSTERINGS)
    assert f"consensus of {len(settings(consensus()))} settings" in DESCRIPTIONS["consensus"]
    with pytest.raises(ValueError, match=r"clustering 'median' is not known; expected one "
                                         r"of \('one-cut', 'consensus'\)"):
        named_clustering("median")


def test_the_command_clusters_by_consensus_when_asked(tmp_path, capsys):
    assert main(["stories", "evaluate", str(STORIES), "--gold", str(GOLD), "--json",
                 "--clustering", "consensus"]) == 0
    by_command = json.loads(capsys.readouterr().out)
    assert by_command == evaluate_files(STORIES, GOLD, config=consensus()).to_json()
    assert by_command != evaluate_files(STORIES, GOLD).to_json()


def test_without_the_encoder_its_weights_in_the_grid_change_nothing(corpus_and_space):
    _, space = corpus_and_space
    assert space.embeddings.shape[1] == 0  # BASE loads no encoder
    with_weights = replace(BASE, consensus=GRID + (("sentence_weight", (0.0, 1.0, 2.0)),))
    assert len(settings(with_weights)) == 3 * len(settings(replace(BASE, consensus=GRID)))
    assert np.array_equal(agreement(space, with_weights),
                          agreement(space, replace(BASE, consensus=GRID)))
