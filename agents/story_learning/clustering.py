"""Sentences clustered into events (paper 4.1, after Li et al. 2012): what each sentence says,
how alike two sentences are, average linkage cut at one distance, small clusters dropped.

The distance between two sentences ``i`` and ``j`` is

    d = 1 - (w_t * tfidf + w_v * verb_object + w_g * vectors + w_s * sentences)
            / (w_t + w_v + w_g + w_s)
          + same_story_penalty * [i and j are of one story]
          + position_penalty * |relative position of i - relative position of j|
          + subject_penalty * [both have a subject and they differ]
          + contrast_penalty * [one is negated and the other not, or one's verb is the
                                other's verb's complement, or both objects have adjectives
                                and share none]

- ``tfidf``: cosine of the TF-IDF vectors (scikit-learn) of the sentences' content lemmas;
- ``verb_object``: cosine of a bag of parse features: the verb (with its particle; "not give"
  when the parse negates it), a negation mark, the object and the object with each of its
  adjectives ("strong drugs"), the verb-object pair, the subject's role;
- ``vectors``: the mean of the GloVe cosines of the two verbs and of the two objects (the
  ``glove`` extra, :mod:`agents.word_vectors`); 0 without vectors;
- ``sentences``: the cosine of the two sentences' embeddings, characters' names replaced by
  ``someone`` (the ``embed`` extra, :mod:`agents.story_learning.sentence_vectors`); without
  the extra the term is left out, with a warning;
- two sentences of one story rarely tell one event, and an event keeps its place in the
  story: the two penalties; "would not give a prescription" is not "gave a prescription",
  nor "refused to give a prescription", nor "bought weak medicine" "bought the strong
  medicine": the contrast penalty, from the parse (a ``neg`` dependent; an ``xcomp`` verb;
  the object's ``amod`` dependents), never from a word list.

Without the sentence encoder (``sentence_vectors="none"``, or the ``embed`` extra not
installed), three constants differ (:data:`CLASSIC`): they were chosen on coffee too, for the
pipeline without it.

Average linkage (:mod:`agents.story_learning.linkage`) merges clusters while their mean
distance is at most ``threshold``, except two clusters told by too many of the same stories:
never when the stories telling both are more than ``max_shared_stories`` of the stories
telling the rarer one (and at least ``min_shared_stories``). The same-story penalty is a mean
over pairs of sentences and fades between two large clusters of the same stories (going to
the bank, leaving it); the constraint does not. Clusters of fewer than ``min_event_size``
sentences are discarded and listed. Sentences with one :attr:`SentenceFeatures.key` (identical once names and
stop words are gone) are one weighted point, which changes nothing in the result and lets
large corpora through; past ``max_points`` distinct points, a random sample of them is
clustered and every other point joins the event of its nearest sampled point (if within
``threshold``; the story constraint is not checked for these).

With a grid of constants (``ClusteringConfig.consensus``; :data:`CONSENSUS`, the best
configuration the project ships, is ``quixote stories learn --clustering consensus``), every
setting of the grid is clustered by this linkage, and the events are those the settings agree
on (:mod:`agents.story_learning.consensus`).

The constants were chosen once, on the coffee corpus only (see ``benchmarks/stories.py``), and
are the same for every corpus.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from agents.numerics import stable
from agents.story_learning.events import DiscardedSentence, EventClustering, LearnedEvent
from agents.story_learning.hidden_imports import imported_without
from agents.story_learning.linkage import average_linkage_labels
from agents.story_learning.naming import distinct_names, event_name, medoid
from agents.story_learning.parsing import SentenceFeatures, load_parser, parse_sentences
from agents.story_learning.written import Sentence, WrittenCorpus
from agents.word_vectors import GloveVectors

__all__ = ["CLASSIC", "CONSENSUS", "ClusteringConfig", "SentenceSpace", "classic",
           "cluster_events", "consensus", "point_labels", "sentence_space"]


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


def _unit_rows(matrix: sp.csr_matrix) -> sp.csr_matrix:
    norms = np.sqrt(np.asarray(matrix.multiply(matrix).sum(axis=1)).ravel())
    norms[norms == 0] = 1.0
    return sp.csr_matrix(sp.diags(1.0 / norms) @ matrix)


def _parse_bag(f: SentenceFeatures) -> list[str]:
    bag = []
    negation = "not " if f.negated else ""  # "would not give" is not "gave"
    verb = f"{negation}{f.verb}" if f.verb else None
    if verb:
        bag.append(f"v:{verb}")
        if " " in f.verb:  # "pull out" is also a kind of "pull"
            bag.append(f"v:{negation}{f.verb.split()[0]}")
    if f.negated:
        bag.append("neg")
    if f.object:
        bag.append(f"o:{f.object}")
        for modifier in f.modifiers:  # "strong drugs" is not "weak drugs"
            bag.append(f"o:{modifier} {f.object}")
        if verb:
            bag.append(f"vo:{verb}|{f.object}")
    if f.subject:
        bag.append(f"s:{f.subject}")
    return bag


def _bag_matrix(bags: Sequence[Sequence[str]]) -> sp.csr_matrix:
    vocabulary: dict[str, int] = {}
    rows, cols = [], []
    for i, bag in enumerate(bags):
        for token in bag:
            rows.append(i)
            cols.append(vocabulary.setdefault(token, len(vocabulary)))
    matrix = sp.csr_matrix((np.ones(len(rows)), (rows, cols)),
                           shape=(len(bags), max(len(vocabulary), 1)))
    matrix.sum_duplicates()
    return _unit_rows(matrix)


def _incidence(bags: Sequence[Sequence[str]]) -> sp.csr_matrix:
    vocabulary: dict[str, int] = {}
    pairs = {(i, vocabulary.setdefault(t, len(vocabulary))) for i, bag in enumerate(bags)
             for t in bag}
    rows, cols = zip(*sorted(pairs), strict=True) if pairs else ((), ())
    return sp.csr_matrix((np.ones(len(rows)), (rows, cols)),
                         shape=(len(bags), max(len(vocabulary), 1)))


def _codes(values: Sequence[str | None]) -> np.ndarray:
    codes: dict[str, int] = {}
    return np.array([-1 if v is None else codes.setdefault(v, len(codes)) for v in values],
                    dtype=np.int64)


def _word_vectors(words: Sequence[str | None], vectors) -> np.ndarray:
    out = np.zeros((len(words), 50 if vectors is not None else 0))
    if vectors is None:
        return out
    for i, word in enumerate(words):
        if word:
            v = vectors.vector(word.split()[0])
            if v is not None and np.any(v):
                out[i] = v / np.linalg.norm(v)
    return out


def _load_vectors(name: str):
    if name == "none":
        return None
    vectors = GloveVectors()
    try:
        vectors.vector("the")
    except ValueError as error:
        warnings.warn(f"{error}; clustering without word vectors (weaker)", stacklevel=3)
        return None
    return vectors


def _embeddings_later(encoder, texts: list[str]) -> Callable[[], np.ndarray]:
    """The function that returns the texts' embeddings (no columns without an encoder): an
    encoder in its own process starts on them now."""
    if encoder is None:
        return lambda: np.zeros((len(texts), 0))
    if hasattr(encoder, "submit"):
        return encoder.submit(texts)
    return lambda: encoder.encode(texts)


def sentence_space(corpus: WrittenCorpus, config: ClusteringConfig | None = None,
                   parser=None, vectors=None, encoder=None) -> SentenceSpace:
    """Parse ``corpus`` and build its points' features (the slow part of clustering);
    ``encoder``: a loaded :class:`~agents.story_learning.sentence_vectors.SentenceEncoder`
    (or one loading in its own process,
    :class:`~agents.story_learning.encoder_process.EncoderProcess`, which encodes while the
    other features are built)."""
    config = config or ClusteringConfig()
    sentences = tuple(corpus.sentences())
    if not sentences:
        raise ValueError(f"{corpus.source}: no sentences to cluster")
    parser = parser or load_parser(config.parser)
    features = tuple(parse_sentences([s.text for s in sentences],
                                     [s.story for s in sentences], parser))
    point_index: dict[tuple, int] = {}
    point_of = np.array([point_index.setdefault(f.key, len(point_index)) for f in features])
    n = len(point_index)
    first = np.zeros(n, dtype=np.int64)
    first[point_of[::-1]] = np.arange(len(sentences))[::-1]
    weights = np.bincount(point_of, minlength=n).astype(np.float64)
    lengths = {story.id: len(story.sentences) for story in corpus.stories}
    relative = np.array([s.position / max(lengths[s.story] - 1, 1) for s in sentences])
    positions = np.bincount(point_of, weights=relative, minlength=n) / weights
    story_ids = {story.id: i for i, story in enumerate(corpus.stories)}
    stories = sp.csr_matrix((np.ones(len(sentences)), (point_of,
                             [story_ids[s.story] for s in sentences])),
                            shape=(n, len(story_ids)))
    stories.sum_duplicates()
    point_features = [features[i] for i in first]
    if vectors is None and config.vectors_weight > 0:
        vectors = _load_vectors(config.vectors)
    if encoder is None and config.sentence_weight > 0:
        from agents.story_learning.sentence_vectors import load_sentence_encoder

        encoder = load_sentence_encoder(config.sentence_vectors)
    embeddings = _embeddings_later(encoder, [f.masked for f in point_features])
    with imported_without("pandas"):  # for data frames, which it is never given here
        from sklearn.feature_extraction.text import TfidfVectorizer

    # IDF over every sentence, as if no point had been merged.
    vectorizer = TfidfVectorizer(analyzer=lambda lemmas: lemmas, norm="l2", sublinear_tf=True)
    vectorizer.fit([f.lemmas or ("",) for f in features])
    tfidf = sp.csr_matrix(vectorizer.transform([f.lemmas or ("",) for f in point_features]))
    verb_codes = _codes([f.verb.split()[0] if f.verb else None for f in point_features]
                        + [f.complement for f in point_features])
    return SentenceSpace(
        sentences=sentences, features=features, point_of=point_of, weights=weights,
        tfidf=tfidf, verb_object=_bag_matrix([_parse_bag(f) for f in point_features]),
        verbs=_word_vectors([f.verb for f in point_features], vectors),
        objects=_word_vectors([f.object if f.object != "person" else None
                               for f in point_features], vectors),
        embeddings=embeddings(), stories=stories, positions=positions, subjects=_codes([f.subject for f in point_features]),
        negated=np.array([f.negated for f in point_features], dtype=bool),
        verb_codes=verb_codes[:n], complements=verb_codes[n:],
        modifiers=_incidence([f.modifiers for f in point_features]))


def _all_pairs_labels(space: SentenceSpace, config: ClusteringConfig,
                      rows: np.ndarray) -> np.ndarray:
    """Labels of points ``rows`` clustered together: one cut, or the grid's consensus."""
    if config.consensus:
        from agents.story_learning.consensus import consensus_labels

        return consensus_labels(space, config, rows)
    return average_linkage_labels(space.distance(config, rows), config.threshold,
                                  space.weights[rows], space.stories[rows],
                                  config.max_shared_stories, config.min_shared_stories)


def point_labels(space: SentenceSpace, config: ClusteringConfig) -> np.ndarray:
    """Cluster label of every point (all-pairs, or a sample and nearest-point assignment;
    with a consensus grid, the sample's consensus and the nearest point by ``config``'s own
    distance and cut)."""
    n = len(space.weights)
    if n <= config.max_points:
        return _all_pairs_labels(space, config, np.arange(n))
    rng = np.random.default_rng(config.seed)
    sample = np.sort(rng.choice(n, size=config.max_points, replace=False,
                                p=space.weights / space.weights.sum()))
    labels = np.full(n, -1, dtype=np.int64)
    labels[sample] = _all_pairs_labels(space, config, sample)
    rest = np.setdiff1d(np.arange(n), sample)
    next_label = labels.max() + 1
    for start in range(0, len(rest), 2000):
        chunk = rest[start:start + 2000]
        distance = space.distance(config, chunk, sample)
        nearest = distance.argmin(axis=1)
        for i, j, d in zip(chunk, nearest, distance[np.arange(len(chunk)), nearest],
                           strict=True):
            if d <= config.threshold:
                labels[i] = labels[sample[j]]
            else:
                labels[i] = next_label
                next_label += 1
    return labels


def cluster_events(corpus: WrittenCorpus, config: ClusteringConfig | None = None, *,
                   parser=None, vectors=None, space: SentenceSpace | None = None,
                   encoder=None) -> EventClustering:
    """The events of ``corpus``: clusters of at least ``config.min_event_size`` sentences, named
    by their medoid's verb and object, in the order of their mean place in the stories; the
    other sentences discarded with the reason. ``parser``/``vectors``/``encoder``/``space`` let
    a caller reuse a loaded model or a parsed corpus."""
    config = config or ClusteringConfig()
    space = space or sentence_space(corpus, config, parser, vectors, encoder)
    if config.sentence_weight and not space.embeddings.shape[1]:
        config = classic(config)  # no encoder (the extra is missing): the classic constants
    labels = point_labels(space, config)
    sentence_labels = labels[space.point_of]
    sizes = np.bincount(sentence_labels)
    empty = {i for i, f in enumerate(space.features) if not f.lemmas and not f.verb}
    kept = [c for c in range(len(sizes)) if sizes[c] >= config.min_event_size]
    events: list[tuple[float, str, tuple[Sentence, ...]]] = []
    for c in kept:
        members = [i for i in np.flatnonzero(sentence_labels == c) if i not in empty]
        if len(members) < config.min_event_size:
            continue
        points = np.unique(space.point_of[members])
        sim = 1.0 - space.distance(replace(config, same_story_penalty=0.0,
                                           position_penalty=0.0), points)
        center = points[medoid(sim, space.weights[points])]
        name = event_name(space.features[int(np.flatnonzero(space.point_of == center)[0])],
                          f"event {len(events) + 1}")
        events.append((float(np.mean(space.positions[space.point_of[members]])), name,
                       tuple(space.sentences[i] for i in members)))
    events.sort(key=lambda e: e[0])
    names = distinct_names([name for _, name, _ in events])
    placed = {s.id for _, _, members in events for s in members}
    discarded = []
    for i, sentence in enumerate(space.sentences):
        if sentence.id in placed:
            continue
        if i in empty:
            reason = "no content word to compare"
        else:
            reason = (f"its cluster has {sizes[sentence_labels[i]]} sentence(s), fewer than "
                      f"the {config.min_event_size} an event needs")
        discarded.append(DiscardedSentence(sentence=sentence, reason=reason))
    return EventClustering(
        corpus=corpus,
        events=tuple(LearnedEvent(name=name, sentences=members)
                     for name, (_, _, members) in zip(names, events, strict=True)),
        discarded=tuple(discarded))
