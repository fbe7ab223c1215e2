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
from dataclasses import replace

import numpy as np
import scipy.sparse as sp

from agents.story_learning.clustering_config import ClusteringConfig, classic
from agents.story_learning.consensus import consensus_labels
from agents.story_learning.events import DiscardedSentence, EventClustering, LearnedEvent
from agents.story_learning.hidden_imports import imported_without
from agents.story_learning.linkage import average_linkage_labels
from agents.story_learning.naming import distinct_names, event_name, medoid
from agents.story_learning.parsing import SentenceFeatures, load_parser, parse_sentences
from agents.story_learning.sentence_space import SentenceSpace
from agents.story_learning.sentence_vectors import load_sentence_encoder
from agents.story_learning.written import Sentence, WrittenCorpus
from agents.word_vectors import GloveVectors

__all__ = ["cluster_events", "point_labels", "sentence_space"]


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
