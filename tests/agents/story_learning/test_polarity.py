"""Whether a sentence denies what it tells (agents/story_learning/polarity.py), and how the
grounding reads a denial (grounding.POLARITY_PENALTY), on the real parser and encoder and the
shipped world file's words."""

from __future__ import annotations

import pytest

from agents.story_learning import grounding
from agents.story_learning.grounding import sentence_votes
from agents.story_learning.polarity import denials, denies, refuses
from agents.story_learning.written import Sentence, WrittenCorpus, WrittenStory


@pytest.fixture(scope="module")
def nlp(spacy_parser):
    return spacy_parser.nlp


DENY = ["He won't prescribe painkillers.", "She would not write him a prescription.",
        "No prescription today, the nurse says.", "I never went back.", "Nothing helped.",
        "Neither doctor would help."]
AFFIRM = ["She wrote me a prescription.", "The doctor gave him a prescription.",
          "No, I said, and left.", "I went to the bank.",
          "She bought a mild painkiller that needs no prescription.",
          "The pills, which need no prescription, were cheap."]


def test_a_negation_or_a_negative_word_denies_and_an_answer_or_a_noun_s_clause_does_not(nlp):
    """A negation inside a clause that describes a noun ("a painkiller that needs no
    prescription") tells the noun's kind: the sentence still tells a purchase."""
    assert [denies(doc) for doc in nlp.pipe(DENY)] == [True] * len(DENY)
    assert [denies(doc) for doc in nlp.pipe(AFFIRM)] == [False] * len(AFFIRM)
    texts = [*DENY, *AFFIRM, DENY[0]]
    assert denials(nlp, texts) == [True] * len(DENY) + [False] * len(AFFIRM) + [True]


def test_a_scots_negative_auxiliary_denies(encoder, words, needs, nlp):
    """"He wasnae givin her a prescription." is one word where English writes two: the parser
    reads no negation in "wasnae", and without the closed class of Scots English's negative
    auxiliaries the sentence was a prescription given."""
    scots = ["Said naw, he wasnae givin her a prescription.", "The doctor couldnae help him.",
             "She cannae wait for the bus."]
    assert [denies(doc) for doc in nlp.pipe(scots)] == [True, True, True]
    assert not denies(nlp("He gave her a prescription and a leaflet."))
    votes = sentence_votes(list(_corpus(scots[:1]).sentences()), encoder, words, needs, nlp)
    assert words.names[votes.entry["1.3"]] == "examination fails"


REFUSE = ["She refuses to prescribe painkillers.", "The GP declined to write one.",
          "He denied me a prescription."]


def test_a_verb_of_refusal_refuses_and_is_no_negation_of_the_grammar(nlp):
    """"Refuses to prescribe" is "would not prescribe" said with a verb: it refuses, and the
    grammar's negation (:func:`denies`) does not see it."""
    assert [refuses(doc) for doc in nlp.pipe(REFUSE)] == [True] * len(REFUSE)
    assert [denies(doc) for doc in nlp.pipe(REFUSE)] == [False] * len(REFUSE)
    assert [refuses(doc) for doc in nlp.pipe([*AFFIRM, *DENY])] == [False] * (
        len(AFFIRM) + len(DENY))


def _corpus(last: list[str]) -> WrittenCorpus:
    return WrittenCorpus(tuple(
        WrittenStory(str(i), (Sentence(f"{i}.1", str(i), 1, "I went to the clinic."),
                              Sentence(f"{i}.2", str(i), 2, "A nurse examined me."),
                              Sentence(f"{i}.3", str(i), 3, text)))
        for i, text in enumerate(last, start=1)), "test")


def test_a_denial_is_read_nearer_the_world_s_denials(encoder, words, needs, nlp, monkeypatch):
    """Each world sentence of the other polarity is POLARITY_PENALTY less near: a prescription
    given ("examination succeeds": none of its sentences denies) is that much less near a
    sentence that denies, and no less near one that does not."""
    corpus = _corpus(["He won't prescribe painkillers.", "She wrote me a prescription."])
    sentences = list(corpus.sentences())
    read = sentence_votes(sentences, encoder, words, needs, nlp)
    penalty = grounding.POLARITY_PENALTY
    assert penalty > 0
    monkeypatch.setattr(grounding, "POLARITY_PENALTY", 0.0)
    unread = sentence_votes(sentences, encoder, words, needs, nlp)
    given = words.names.index("examination succeeds")
    assert read.cosines["1.3"][given] == pytest.approx(
        unread.cosines["1.3"][given] - penalty, abs=1e-6)
    assert read.cosines["2.3"][given] == pytest.approx(unread.cosines["2.3"][given], abs=1e-6)


def test_between_the_outcomes_a_denial_is_the_one_that_denies(encoder, words, needs, nlp):
    """A refusal told as a denial within the context margin of a prescription given is the
    refusal, however near the prescriptions its other words are, and so is one told with a
    verb of refusal ("She refuses to prescribe painkillers."); the world's own sentences of
    refusal ("The doctor refused to give me a prescription.") are read against either
    polarity alike, so that a refusal told with neither ("He turned down her request ...")
    and a prescription given are read as before."""
    corpus = _corpus(["At the end she said she could not prescribe strong painkillers.",
                      "She said she did not feel comfortable prescribing strong painkillers.",
                      "She gave me a prescription.", "She refused to give me a prescription.",
                      "She refuses to prescribe painkillers.",
                      "He turned down her request for a prescription."])
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs, nlp)
    told = [words.names[votes.entry[f"{i}.3"]] for i in range(1, 7)]
    assert told == ["examination fails", "examination fails", "examination succeeds",
                    "examination fails", "examination fails", "examination fails"]
