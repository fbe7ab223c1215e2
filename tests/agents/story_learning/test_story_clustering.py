"""Sentences -> events on a small corpus written for these tests, with the real spaCy model."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.spatial.distance import pdist, squareform
from sklearn.metrics import adjusted_rand_score

from agents.numerics import DECIMALS
from agents.story_learning.clustering import cluster_events, sentence_space
from agents.story_learning.clustering_config import ClusteringConfig
from agents.story_learning.evaluation import cluster_scores, read_gold_text
from agents.story_learning.linkage import average_linkage_labels
from agents.story_learning.naming import distinct_names
from agents.story_learning.parsing import (
    MAIN,
    OTHER,
    LexicalParser,
    SpacyParser,
    load_parser,
    parse_sentences,
)
from agents.story_learning.reading import read_stories_text

# Eight errands: leave home, get cash, buy medicine, go home; told in different words, with
# two stray sentences (the weather, a song).
ERRANDS = """\
Ana left her house.
Ana withdrew money at the bank.
Ana bought medicine at the pharmacy.
Ana went back home.

Ben walked out of his house.
Ben took cash from the bank.
It was raining hard.
Ben paid for his medicine.
Ben returned home.

Cleo left the house early.
Cleo got some money from the bank.
Cleo purchased the pills.
Cleo went home.

Dan stepped out of his house.
Dan withdrew cash from the ATM.
Dan bought the medicine.
Dan walked back home.

Eve left her house.
Eve drew money from the bank.
Eve paid for the medicine.
Eve sang a song.
Eve returned home.

Finn left the house.
Finn withdrew some money.
Finn bought his pills at the pharmacy.
Finn went back home.
"""
GOLD_EVENTS = {
    "leave": ["1.1", "2.1", "3.1", "4.1", "5.1", "6.1"],
    "cash": ["1.2", "2.2", "3.2", "4.2", "5.2", "6.2"],
    "buy": ["1.3", "2.4", "3.3", "4.3", "5.3", "6.3"],
    "home": ["1.4", "2.5", "3.4", "4.4", "5.5", "6.4"],
}


@pytest.fixture(scope="session")
def errands():
    return read_stories_text(ERRANDS, "<errands>")


def gold():
    return read_gold_text("".join(f"@ {name}\n" + "".join(f"{i} x\n" for i in ids) + "###\n"
                                  for name, ids in GOLD_EVENTS.items()), "<gold>")


def test_spacy_features(spacy_parser):
    texts = ["John walked into the bank.", "Sally handed John the bag.",
             "John pulled out a gun.", "John decided to rob the bank.", "The police arrived."]
    features = parse_sentences(texts, ["1"] * len(texts), spacy_parser)
    walk, hand, pull, rob, police = features
    assert (walk.verb, walk.preposition, walk.object, walk.subject) == ("walk", "into", "bank",
                                                                        MAIN)
    assert (hand.verb, hand.object, hand.subject) == ("hand", "bag", OTHER)
    assert (pull.verb, pull.object) == ("pull out", "gun")
    assert rob.verb == "rob" and rob.object == "bank"
    assert police.subject == "police"
    # characters' names never count as content words
    assert all("john" not in f.lemmas and "sally" not in f.lemmas for f in features)


def test_identical_texts_parse_once_and_alike(spacy_parser):
    features = parse_sentences(["Ana paid.", "Ana  paid.", "Ana paid."], ["1", "2", "3"],
                               spacy_parser)
    assert features[0] == features[1] == features[2]


def test_the_entity_recognizer_reads_a_few_sentences_per_proper_noun(spacy_parser):
    from agents.story_learning.parsing import NAMES_SAMPLE, _recognize_people

    nlp = spacy_parser.nlp
    texts = [f"Mary walked to shop number {n}." for n in range(NAMES_SAMPLE + 3)]
    texts += ["The clerk smiled.", "Then Mary met Tom Baker at the bank."]
    docs = list(nlp.pipe(texts, disable=["ner"]))
    _recognize_people(nlp.get_pipe("ner"), docs, 16)
    read = [doc.has_annotation("ENT_IOB") for doc in docs]
    # Mary's first sentences, not her later ones nor the one without a proper noun; the
    # last for Tom Baker's sake
    assert read == [True] * NAMES_SAMPLE + [False] * 3 + [False, True]
    assert {"mary", "tom", "baker"} <= {t.lower_ for doc in docs for e in doc.ents
                                        if e.label_ == "PERSON" for t in e}


def test_the_characters_are_those_of_every_sentence_read(spacy_parser):
    from agents.story_learning.parsing import _recognize_people, _spacy_names

    nlp = spacy_parser.nlp
    path = Path(__file__).parents[3] / "agents" / "data" / "pharmacy_world_stories.txt"
    corpus = read_stories_text(path.read_text(encoding="utf-8"), "free text")
    texts = list(dict.fromkeys(" ".join(s.text.split()) for s in corpus.sentences()))
    every = _spacy_names(list(nlp.pipe(texts)))
    docs = list(nlp.pipe(texts, disable=["ner"]))
    _recognize_people(nlp.get_pipe("ner"), docs, 256)
    assert sum(doc.has_annotation("ENT_IOB") for doc in docs) < len(docs) / 2
    assert len(every) >= 5  # the free text names its characters
    assert _spacy_names(docs) == every


def test_lexical_fallback_features():
    walk, pay = LexicalParser().parse(["Maria walked to the pharmacy.", "Maria pays for pills."],
                                      ["1", "1"])
    assert walk.verb == "walk" and walk.object == "pharmacy" and walk.preposition == "to"
    assert pay.lemmas == ("pay", "pill")


def test_unknown_parser():
    with pytest.raises(ValueError, match="unknown parser 'bert'"):
        load_parser("bert")


def test_model_weights_are_the_pinned_ones(spacy_parser):
    assert isinstance(spacy_parser, SpacyParser)
    assert spacy_parser.nlp.meta["version"] == "3.8.0"


def test_errand_events(spacy_parser, errands):
    clustering = cluster_events(errands, parser=spacy_parser)
    scores = cluster_scores(clustering, gold())
    assert scores.bcubed_f1 > 0.9 and len(clustering.events) == 4
    # the events come in story order, named by a medoid's verb and object
    names = [e.name for e in clustering.events]
    assert names[0].startswith("leave") and names[-1].split()[0] in ("go", "return", "walk")
    stray = {d.sentence.text: d.reason for d in clustering.discarded}
    assert {"It was raining hard.", "Eve sang a song."} <= set(stray)
    assert all("fewer than the 4 an event needs" in r for r in stray.values())


def test_word_vectors_join_synonyms(spacy_parser, errands):
    # "purchased" shares no lemma with "bought" or "paid"; GloVe knows they are alike.
    config = replace(ClusteringConfig(), vectors="glove", vectors_weight=0.5)
    clustering = cluster_events(errands, config, parser=spacy_parser)
    assert {d.sentence.text for d in clustering.discarded} == {"It was raining hard.",
                                                               "Eve sang a song."}
    assert cluster_scores(clustering, gold()).bcubed_f1 == 1.0


def test_same_story_penalty_is_the_share_of_pairs_from_one_story(spacy_parser, errands):
    space = sentence_space(errands, parser=spacy_parser)
    config = ClusteringConfig()
    added = space.distance(config) - space.distance(replace(config, same_story_penalty=0.0))
    a, b = space.point_of[0], space.point_of[1]  # "Ana left her house." / "Ana withdrew ..."
    members = [[s for s, p in zip(space.sentences, space.point_of, strict=True) if p == q]
               for q in (a, b)]
    pairs = [(x.story == y.story) for x in members[0] for y in members[1]]
    assert len(members[0]) > 1  # identical once stop words and names are gone: one point
    # both distances are rounded to agents.numerics.DECIMALS places: their difference to twice
    assert added[a, b] == pytest.approx(config.same_story_penalty * sum(pairs) / len(pairs),
                                        abs=2 * 10.0 ** -DECIMALS)


def test_baseline_is_weaker_here_too(spacy_parser, errands):
    base = ClusteringConfig(verb_object_weight=0, vectors_weight=0, same_story_penalty=0,
                            position_penalty=0, threshold=0.8, vectors="none",
                            sentence_weight=0)
    default = cluster_scores(cluster_events(errands, parser=spacy_parser), gold())
    baseline = cluster_scores(cluster_events(errands, base, parser=spacy_parser), gold())
    assert baseline.bcubed_f1 < default.bcubed_f1


def test_sample_and_assign_places_every_sentence(spacy_parser, errands):
    exact = cluster_events(errands, parser=spacy_parser)
    sampled = cluster_events(errands, ClusteringConfig(max_points=12), parser=spacy_parser)
    assert sum(len(e.sentences) for e in sampled.events) + len(sampled.discarded) \
        == errands.sentence_count
    assert cluster_scores(sampled, gold()).bcubed_f1 > 0.7 * cluster_scores(exact, gold()).bcubed_f1


def test_lexical_pipeline_runs(errands):
    clustering = cluster_events(errands, ClusteringConfig(parser="lexical", vectors="none"))
    assert clustering.events and cluster_scores(clustering, gold()).bcubed_f1 > 0.5


@pytest.mark.parametrize(("field", "value"), [("min_event_size", 0), ("vectors", "w2v"),
                                              ("tfidf_weight", -1.0), ("max_points", 1)])
def test_bad_config(field, value):
    with pytest.raises(ValueError, match=field.split("_")[0]):
        ClusteringConfig(**{field: value})


def test_average_linkage_matches_scipy():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(60, 4))
    labels = average_linkage_labels(squareform(pdist(points)), 2.0)
    reference = fcluster(linkage(pdist(points), "average"), 2.0, "distance")
    assert adjusted_rand_score(labels, reference) == 1.0
    # a point of weight 3 is three identical points
    tripled = np.repeat(points[:20], 3, axis=0)
    reference = fcluster(linkage(pdist(tripled), "average"), 1.8, "distance")
    weighted = average_linkage_labels(squareform(pdist(points[:20])), 1.8, np.full(20, 3))
    assert adjusted_rand_score(np.repeat(weighted, 3), reference) == 1.0


def test_distinct_names():
    assert distinct_names(["pay", "pay", "go", "pay"]) == ["pay", "pay 2", "go", "pay 3"]


def test_missing_extra_falls_back_with_a_warning(monkeypatch):
    from agents.story_learning import parsing

    monkeypatch.setattr(parsing, "MODEL_PACKAGE", "no_such_model_package")
    with pytest.warns(UserWarning, match="lexical fallback.*less well"):
        parser = load_parser("auto")
    assert isinstance(parser, LexicalParser)
    with pytest.raises(ValueError, match=r"quixote-study\[nlp\]"):
        load_parser("spacy")


def test_weights_other_than_the_pinned_ones_are_refused(monkeypatch):
    from agents.story_learning import parsing

    monkeypatch.setattr(parsing, "MODEL_WEIGHTS_SHA256",
                        {**parsing.MODEL_WEIGHTS_SHA256, "parser/model": "0" * 64})
    with pytest.raises(ValueError, match="file parser/model has SHA-256 .* expected 0000"):
        SpacyParser().nlp  # noqa: B018
