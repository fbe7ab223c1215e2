"""Consensus clustering: the events that many settings of the constants agree on.

One cut of one distance decides every pair of sentences at once; a pair just inside the cut
under one weighting of the similarities is just outside it under another. Evidence
accumulation (Fred and Jain 2005) asks instead how often two sentences end up in one event
over a grid of settings:

    agreement(i, j) = share of the settings under which i and j are in one event
                      (a cluster of at least ``min_event_size`` sentences)

and clusters ``1 - agreement`` by the same average linkage, story constraint included, cut at
``consensus_cut``. Two sentences that are one event under most weightings stay together; a
merge that only one corner of the grid makes does not survive. The grid
(:data:`agents.story_learning.clustering.CONSENSUS`) and the cut were chosen on five crowd
corpora, restaurant held out (``benchmarks/stories.py --choose
airport,coffee,movie,new_movie,robbery --grid consensus``); on coffee alone, the grid is the
same and the cut 0.7.

The distance of a setting depends on its weights and penalties, not on its cut, so it is
computed once for all the cuts of the grid. Without the sentence encoder (the ``embed``
extra missing) the grid's encoder weights change nothing: settings that differ only there are
clustered once and counted for each.
"""

from __future__ import annotations

import itertools
from collections import Counter
from dataclasses import replace

import numpy as np

from agents.story_learning.clustering_config import ClusteringConfig
from agents.story_learning.linkage import average_linkage_labels
from agents.story_learning.sentence_space import SentenceSpace

__all__ = ["agreement", "consensus_labels", "settings"]


def settings(config: ClusteringConfig) -> list[ClusteringConfig]:
    """Every setting of ``config.consensus`` (its grid), the other constants as in ``config``."""
    keys = [key for key, _ in config.consensus]
    return [replace(config, consensus=(), **dict(zip(keys, values, strict=True)))
            for values in itertools.product(*(values for _, values in config.consensus))]


def agreement(space: SentenceSpace, config: ClusteringConfig,
              rows: np.ndarray | None = None) -> np.ndarray:
    """Points ``rows`` (default all) x the same: the share of the grid's settings under which
    the two points are in one cluster of at least ``config.min_event_size`` sentences."""
    rows = np.arange(len(space.weights)) if rows is None else rows
    weights, stories = space.weights[rows], space.stories[rows]
    total = np.zeros((len(rows), len(rows)))
    grid = settings(config)
    # One distance for all the cuts of a weighting (its first setting's), each cut once.
    by_distance: dict[tuple, tuple[ClusteringConfig, Counter[float]]] = {}
    for setting in grid:
        _, cuts = by_distance.setdefault(_distance_key(space, setting), (setting, Counter()))
        cuts[setting.threshold] += 1
    for setting, cuts in by_distance.values():
        distance = space.distance(setting, rows)
        for threshold, count in cuts.items():
            labels = average_linkage_labels(distance, threshold, weights, stories,
                                            setting.max_shared_stories,
                                            setting.min_shared_stories)
            sizes = np.bincount(labels, weights=weights)
            # Only events count: sentences left in a small cluster agree with nobody.
            event = np.where(sizes[labels] >= setting.min_event_size, labels, -1)
            total += count * ((event[:, None] == event[None, :]) & (event[:, None] >= 0))
    return total / len(grid)


def _distance_key(space: SentenceSpace, config: ClusteringConfig) -> tuple:
    """What the distance of a setting depends on: everything but its cut, and not the weight
    of a channel the space lacks (no encoder, no word vectors)."""
    sentence = config.sentence_weight if space.embeddings.shape[1] else 0.0
    vectors = config.vectors_weight if space.verbs.shape[1] else 0.0
    return (config.tfidf_weight, config.verb_object_weight, vectors, sentence,
            config.same_story_penalty, config.position_penalty, config.subject_penalty,
            config.contrast_penalty)


def consensus_labels(space: SentenceSpace, config: ClusteringConfig,
                     rows: np.ndarray | None = None) -> np.ndarray:
    """Cluster label of every point of ``rows`` (default all): average linkage of
    ``1 - agreement``, merging while it is at most ``config.consensus_cut``, under the story
    constraint of ``config``."""
    rows = np.arange(len(space.weights)) if rows is None else rows
    distance = 1.0 - agreement(space, config, rows)
    np.fill_diagonal(distance, 0.0)
    return average_linkage_labels(distance, config.consensus_cut, space.weights[rows],
                                  space.stories[rows], config.max_shared_stories,
                                  config.min_shared_stories)
