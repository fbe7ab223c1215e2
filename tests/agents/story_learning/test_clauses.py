"""The clauses of a sentence that tells several steps (agents/story_learning/clauses.py), and
how the grounding reads one of going into a building and a step there, on the real parser and
encoder and the shipped world file's words."""

from __future__ import annotations

from agents.story_learning.clauses import clauses
from agents.story_learning.events import EventClustering, LearnedEvent
from agents.story_learning.grounding import refine_events, sentence_votes
from agents.story_learning.written import Sentence, WrittenCorpus, WrittenStory


def test_each_verb_coordinated_with_the_root_is_a_clause_with_the_first_clause_s_subject(
        spacy_parser):
    nlp = spacy_parser.nlp
    assert clauses(nlp("I went to the pharmacy and bought the strong medicine.")) == (
        "I went to the pharmacy.", "I bought the strong medicine.")
    assert clauses(nlp("I left the clinic, went to the bank and took out forty dollars.")) == (
        "I left the clinic.", "I went to the bank.", "I took out forty dollars.")
    assert clauses(nlp("I went to the clinic and the nurse examined me.")) == (
        "I went to the clinic.", "The nurse examined me.")
    assert clauses(nlp("Went to the bank and got cash.")) == ("Went to the bank.", "Got cash.")
    for one in ["I went to the pharmacy to buy my pills.", "I left.", "Cash from the bank.",
                "The bank and the pharmacy were closed."]:
        assert clauses(nlp(one)) == ()


def _story(texts: list[str]) -> WrittenCorpus:
    return WrittenCorpus((WrittenStory("1", tuple(
        Sentence(f"1.{j}", "1", j, text) for j, text in enumerate(texts, start=1))),), "test")


def test_going_into_a_building_and_a_step_there_in_one_sentence_is_that_step(
        encoder, words, needs, spacy_parser):
    """"I went to the pharmacy and bought the strong medicine." right after the doctor's
    prescription is as near going into the pharmacy, and the story had the teller in the
    doctor's office, where a prescription is allowed: read whole, it is a second
    prescription, and the story buys nothing. Its clauses tell going into the pharmacy and the
    purchase there: it is the purchase, told in the pharmacy, and it leaves the event of going
    into the pharmacy that the clustering put it in for the purchase's. Read without the
    parse, the sentence is not the purchase."""
    corpus = _story(["I went to the bank and took out cash.", "Then I went to the clinic.",
                     "The doctor looked at my back.", "And he gave me a prescription.",
                     "I went to the pharmacy and bought the strong medicine.",
                     "Then I went home."])
    sentences = list(corpus.sentences())
    votes = sentence_votes(sentences, encoder, words, needs, spacy_parser.nlp)
    told = {i: words.names[e] for i, e in votes.entry.items()}
    assert told == {"1.1": "Withdraw money", "1.2": "Go inside Clinic", "1.3": "Get examined",
                    "1.4": "examination succeeds", "1.5": "Purchase strong drugs",
                    "1.6": "Go inside House"}
    assert votes.two_steps == {"1.5"}  # "took out cash" reads as the withdrawal whole
    whole = sentence_votes(sentences, encoder, words, needs)  # no parse: no clauses
    assert words.names[whole.entry["1.5"]] != "Purchase strong drugs"

    stories = [["I went to the doctor's office.", "She gave me a prescription.",
                "I went to the pharmacy and bought the strong medicine."],
               *[["I went to the pharmacy.", "I bought the strong pills."]] * 4]
    corpus = WrittenCorpus(tuple(WrittenStory(str(k), tuple(
        Sentence(f"{k}.{j}", str(k), j, text) for j, text in enumerate(texts, start=1)))
        for k, texts in enumerate(stories, start=1)), "test")
    by_id = {s.id: s for s in corpus.sentences()}
    clustering = EventClustering(corpus, tuple(
        LearnedEvent(name, tuple(by_id[i] for i in ids)) for name, ids in [
            ("go to office", ["1.1"]), ("prescribe", ["1.2"]),
            ("go to pharmacy", ["1.3", "2.1", "3.1", "4.1", "5.1"]),
            ("buy drugs", ["2.2", "3.2", "4.2", "5.2"])]), ())
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs, spacy_parser.nlp)
    refined = {e.name: {s.id for s in e.sentences}
               for e in refine_events(clustering, votes, words).events}
    assert refined["go to pharmacy"] == {"2.1", "3.1", "4.1", "5.1"}
    assert refined["buy drugs"] == {"1.3", "2.2", "3.2", "4.2", "5.2"}


def test_leaving_a_building_and_going_into_another_in_one_sentence_is_going_into_it(
        encoder, words, needs, spacy_parser):
    """"I left the clinic and went to the doctor's office." reads whole as leaving the clinic,
    and the story's next examination is then told outside every building. Its clauses tell
    leaving the clinic and, at least as clearly as the whole sentence tells that, going into
    the doctor's office: it is going into the doctor's office (leaving the clinic goes without
    saying). A clause that reads nearest going into a building less clearly than the sentence
    reads as leaving is an aside, and the sentence stays leaving ("She left the bank and looked
    at her watch.")."""
    corpus = _story(["I went to the clinic.", "A nurse examined me.",
                     "She would not give me a prescription.",
                     "I left the clinic and went to the doctor's office.",
                     "The doctor examined me.", "She left the bank and looked at her watch."])
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs, spacy_parser.nlp)
    told = {i: words.names[e] for i, e in votes.entry.items()}
    assert told["1.4"] == "Go inside Doctor's office"
    assert told["1.5"] == "Get examined"
    assert "1.4" in votes.two_steps
    assert "1.6" not in votes.two_steps
