"""A corpus's distinct sentences as points, with everything their distance is made of
(:mod:`agents.story_learning.clustering` builds it and states the distance)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from agents.numerics import stable
from agents.story_learning.clustering_config import ClusteringConfig
from agents.story_learning.parsing import SentenceFeatures
from agents.story_learning.written import Sentence

__all__ = ["SentenceSpace"]


@dataclass(frozen=True)
class SentenceSpace:
    """The corpus's distinct points and their similarities, before any cut."""

    sentences: tuple[Sentence, ...]
    features: tuple[SentenceFeatures, ...]
    point_of: np.ndarray
    """Sentence index -> point index."""
    weights: np.ndarray
    """Point -> how many sentences it stands for."""
    tfidf: sp.csr_matrix
    """Point x lemma, rows L2-normalised."""
    verb_object: sp.csr_matrix
    """Point x parse feature, rows L2-normalised."""
    verbs: np.ndarray
    """Point x dimension: unit GloVe vector of the verb (zeros when unknown)."""
    objects: np.ndarray
    """Point x dimension: unit GloVe vector of the object (zeros when unknown)."""
    embeddings: np.ndarray
    """Point x dimension: unit embedding of the point's first sentence, names masked (no
    columns without the encoder)."""
    stories: sp.csr_matrix
    """Point x story: how many of the point's sentences are in each story."""
    positions: np.ndarray
    """Point -> mean relative position of its sentences (0 first, 1 last)."""
    subjects: np.ndarray
    """Point -> a code of its subject (-1: none)."""
    negated: np.ndarray
    """Point -> whether its verb is negated."""
    verb_codes: np.ndarray
    """Point -> a code of its verb's lemma without particle (-1: none)."""
    complements: np.ndarray
    """Point -> the code, among the verbs', of its verb's complement (-1: none)."""
    modifiers: sp.csr_matrix
    """Point x adjective of its object (0/1)."""

    def distance(self, config: ClusteringConfig, rows: np.ndarray | None = None,
                 columns: np.ndarray | None = None) -> np.ndarray:
        """The module's distance between points ``rows`` and ``columns`` (default all)."""
        n = len(self.weights)
        rows = np.arange(n) if rows is None else rows
        columns = rows if columns is None else columns
        vector_weight = config.vectors_weight if self.verbs.shape[1] else 0.0
        sentence_weight = config.sentence_weight if self.embeddings.shape[1] else 0.0
        total = (config.tfidf_weight + config.verb_object_weight + vector_weight
                 + sentence_weight)
        sim = config.tfidf_weight * (self.tfidf[rows] @ self.tfidf[columns].T).toarray()
        sim += config.verb_object_weight * (
            self.verb_object[rows] @ self.verb_object[columns].T).toarray()
        if vector_weight:
            sim += vector_weight * 0.5 * (self.verbs[rows] @ self.verbs[columns].T
                                          + self.objects[rows] @ self.objects[columns].T)
        if sentence_weight:
            sim += sentence_weight * (self.embeddings[rows] @ self.embeddings[columns].T)
        distance = 1.0 - sim / total
        shared = (self.stories[rows] @ self.stories[columns].T).toarray()
        shared /= np.outer(self.weights[rows], self.weights[columns])
        distance += config.same_story_penalty * shared
        distance += config.position_penalty * np.abs(
            self.positions[rows][:, None] - self.positions[columns][None, :])
        if config.subject_penalty:
            a, b = self.subjects[rows][:, None], self.subjects[columns][None, :]
            distance += config.subject_penalty * ((a != b) & (a >= 0) & (b >= 0))
        if config.contrast_penalty:
            negated_a = self.negated[rows][:, None]
            contrast = negated_a != self.negated[columns][None, :]
            count = np.asarray(self.modifiers.sum(axis=1)).ravel()
            shared_modifiers = (self.modifiers[rows] @ self.modifiers[columns].T).toarray()
            verbs, complements = self.verb_codes, self.complements
            contrast |= ((complements[rows][:, None] >= 0)
                         & (complements[rows][:, None] == verbs[columns][None, :]))
            contrast |= ((complements[columns][None, :] >= 0)
                         & (complements[columns][None, :] == verbs[rows][:, None]))
            contrast |= ((count[rows][:, None] > 0) & (count[columns][None, :] > 0)
                         & (shared_modifiers == 0))
            distance += config.contrast_penalty * contrast
        np.maximum(distance, 0.0, out=distance)
        if columns is rows:
            np.fill_diagonal(distance, 0.0)
        return stable(distance)  # the same merges on every processor's kernels
