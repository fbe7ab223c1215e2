"""How sentences become events: the constants of :mod:`agents.story_learning.clustering`,
the configuration without the sentence encoder (:data:`CLASSIC`) and the consensus grid the
project ships (:data:`CONSENSUS`)."""

from __future__ import annotations

from dataclasses import dataclass, replace

__all__ = ["CLASSIC", "CONSENSUS", "CONSENSUS_KEYS", "ClusteringConfig", "classic", "consensus"]


@dataclass(frozen=True)
class ClusteringConfig:
    """How sentences become events; the defaults are the constants the project ships."""

    tfidf_weight: float = 1.0
    """Weight of the TF-IDF cosine of content lemmas."""
    verb_object_weight: float = 1.0
    """Weight of the cosine of the parse's verb, object and subject features."""
    vectors_weight: float = 0.0
    """Weight of the GloVe similarity of verbs and objects (ignored when ``vectors`` is
    ``none``)."""
    same_story_penalty: float = 0.4
    """Added to the distance of two sentences of one story."""
    position_penalty: float = 0.7
    """Times the difference of the two sentences' relative positions (0 first, 1 last)."""
    subject_penalty: float = 0.3
    """Added when both sentences have a subject and they differ ("Sally hands John the bag"
    is not "John hands Sally the note")."""
    contrast_penalty: float = 0.3
    """Added when one sentence's verb is negated and the other's not, or one's verb is the
    verb the other's governs ("gave" and "refused to give"), or both objects have adjectives
    and none is shared ("strong drugs", "weak medicine")."""
    threshold: float = 0.75
    """Average linkage merges two clusters while their mean distance is at most this."""
    max_shared_stories: float = 0.2
    """Two clusters are never merged when the stories telling both, over the stories telling
    the rarer one, exceed this share (1: no constraint; see :mod:`.linkage`)."""
    min_shared_stories: int = 2
    """... and at least this many stories tell both."""
    min_event_size: int = 4
    """Clusters of fewer sentences are discarded (Li et al. keep clusters of at least 4)."""
    sentence_weight: float = 1.0
    """Weight of the cosine of the sentence embeddings (ignored when ``sentence_vectors`` is
    ``none`` or the extra is not installed)."""
    vectors: str = "glove"
    """Word vectors: ``glove`` (the extra, falls back to ``none`` with a warning) or ``none``;
    not loaded while ``vectors_weight`` is 0."""
    sentence_vectors: str = "minilm"
    """Sentence encoder: ``minilm`` (the ``embed`` extra, falls back to ``none`` with a
    warning) or ``none``; not loaded while ``sentence_weight`` is 0."""
    parser: str = "auto"
    """``auto`` (spaCy if installed, else the lexical fallback), ``spacy`` or ``lexical``."""
    max_points: int = 6000
    """Distinct sentences clustered all-pairs; beyond, a sample of this many is."""
    seed: int = 0
    """Seed of that sample."""
    consensus: tuple[tuple[str, tuple[float, ...]], ...] = ()
    """A grid of constants (``(("threshold", (0.7, 0.8)), ...)``): when given, the events
    are those the grid's settings agree on (:mod:`.consensus`) instead of one cut; empty
    (the default): one cut."""
    consensus_cut: float = 0.65
    """With a grid: two clusters merge while they are one event in at least ``1 -
    consensus_cut`` of its settings, on average over their sentences."""

    def __post_init__(self) -> None:
        weights = (self.tfidf_weight, self.verb_object_weight, self.vectors_weight,
                   self.sentence_weight)
        if min(weights) < 0 or sum(weights) <= 0:
            raise ValueError("similarity weights (tfidf, verb_object, vectors, sentence) must "
                             f"be >= 0 and not all 0, got {weights}")
        if self.min_event_size < 1:
            raise ValueError(f"min_event_size must be >= 1, got {self.min_event_size}")
        if self.vectors not in ("glove", "none"):
            raise ValueError(f"vectors must be glove or none, got {self.vectors!r}")
        if self.sentence_vectors not in ("minilm", "none"):
            raise ValueError("sentence_vectors must be minilm or none, got "
                             f"{self.sentence_vectors!r}")
        if not 0.0 <= self.max_shared_stories <= 1.0:
            raise ValueError(f"max_shared_stories must be in [0, 1], got {self.max_shared_stories}")
        if self.min_shared_stories < 1:
            raise ValueError(f"min_shared_stories must be >= 1, got {self.min_shared_stories}")
        if self.max_points < 2:
            raise ValueError(f"max_points must be >= 2, got {self.max_points}")
        for key, values in self.consensus:
            if key not in CONSENSUS_KEYS:
                raise ValueError(f"consensus: {key!r} cannot be varied; one of "
                                 f"{', '.join(CONSENSUS_KEYS)}")
            if not values:
                raise ValueError(f"consensus: no values for {key!r}")
        if not 0.0 < self.consensus_cut <= 1.0:
            raise ValueError(f"consensus_cut must be in (0, 1], got {self.consensus_cut}")


CONSENSUS_KEYS = ("tfidf_weight", "verb_object_weight", "vectors_weight", "sentence_weight",
                  "same_story_penalty", "position_penalty", "subject_penalty",
                  "contrast_penalty", "threshold")
"""The constants a consensus grid may vary."""


CLASSIC = {"sentence_weight": 0.0, "sentence_vectors": "none", "verb_object_weight": 0.5,
           "threshold": 0.85}
"""The constants that differ without the sentence encoder (chosen on coffee like the others,
for the pipeline without it)."""


CONSENSUS = {"consensus": (("sentence_weight", (0.0, 0.5, 1.0, 2.0)),
                           ("verb_object_weight", (0.5, 1.0)),
                           ("position_penalty", (0.5, 0.7, 1.0)),
                           ("threshold", (0.65, 0.7, 0.75, 0.8, 0.85, 0.9))),
             "consensus_cut": 0.65}
"""The best configuration the project ships (``quixote stories learn --clustering
consensus``): the events that 144 settings of the encoder's, the parse's and the position's
weights and of the cut agree on, the other constants as shipped. Grid and cut chosen among
candidates on the crowd corpora other than restaurant (``benchmarks/stories.py --choose
airport,coffee,movie,new_movie,robbery --grid consensus``)."""


def consensus(config: ClusteringConfig | None = None) -> ClusteringConfig:
    """``config`` (default: the shipped one) clustered by :data:`CONSENSUS`: slower (every
    setting of the grid is clustered) and, on the crowd corpora, better."""
    return replace(config or ClusteringConfig(), **CONSENSUS)


def classic(config: ClusteringConfig | None = None) -> ClusteringConfig:
    """``config`` (default: the shipped one) without the sentence encoder, with the constants
    chosen for that pipeline: what runs when the ``embed`` extra is not installed."""
    return replace(config or ClusteringConfig(), **CLASSIC)
