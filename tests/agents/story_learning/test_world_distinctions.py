"""Events that keep what the world distinguishes (agents/story_learning/grounding.py's
refine_events, roles.py): opposite directions, strong and weak purchases, a prescription
given and refused are never one event however alike they are worded; roles are one person;
negation and "either / too" keep their scope. On sentences written for these tests, the real
parser and encoder, and the shipped world file's words."""

from __future__ import annotations

import pytest

from agents.story_learning.events import DiscardedSentence, EventClustering, LearnedEvent
from agents.story_learning.grounding import ground_events, refine_events, sentence_votes
from agents.story_learning.pipeline import learn_stories
from agents.story_learning.reading import read_stories_text
from agents.story_learning.roles import find_roles, role_texts
from agents.story_learning.world_needs import WorldNeeds
from agents.world_tables import compile_world


@pytest.fixture(scope="module")
def parser(spacy_parser):
    return spacy_parser


def _story(who: str, steps: list[str]) -> str:
    return "\n".join(step.format(who=who) for step in steps)


SUCCESS = ["{who} left the house.", "{who} went into the clinic.",
           "The nurse examined the sore back.", "The nurse gave a prescription.",
           "{who} went out of the clinic.", "{who} went into the bank.",
           "{who} took out some cash.", "{who} went out of the bank.",
           "{who} went into the pharmacy.", "{who} bought the painkillers with the prescription.",
           "{who} went out of the pharmacy.", "{who} went home."]
REFUSALS = ["{who} left the house.", "{who} went into the clinic.",
            "The doctor examined the sore back.", "The doctor would not prescribe anything.",
            "{who} went out of the clinic.", "{who} went into the doctor's office.",
            "The GP examined the sore back.", "The GP would not prescribe anything either.",
            "{who} went out of the doctor's office.", "{who} went into the bank.",
            "{who} took out some cash.", "{who} went out of the bank.",
            "{who} went into the pharmacy.", "{who} bought some painkillers over the counter.",
            "{who} went out of the pharmacy.", "{who} went home."]
PEOPLE = ["I", "She", "He", "We", "They", "Ann"]
ALIKE = "\n\n".join(_story(who, steps) for who in PEOPLE for steps in (SUCCESS, REFUSALS)) + "\n"
"""Twelve errands whose distinct steps are worded alike: in and out of each building, the
painkillers bought with the prescription or over the counter, the refusals with "either"."""


@pytest.fixture(scope="module")
def learned(encoder, parser):
    corpus = read_stories_text(ALIKE, "<alike>", "plain")
    return learn_stories(corpus, check_agent=False, encoder=encoder, parser=parser)


def _mapped(learned, text: str) -> tuple[str, str]:
    """(event, the action or outcome it is told as) of the sentences written ``text``."""
    events = {e for e in learned.clustering.events for s in e.sentences if s.text == text}
    assert len(events) == 1, (text, events)
    event = events.pop()
    proposal = next(p for p in learned.proposed.proposals if p.event == event.name)
    return event.name, proposal.matched[0].label


def test_worded_alike_the_world_s_distinct_steps_are_distinct_events(learned):
    pairs = [("I bought the painkillers with the prescription.",
              "I bought some painkillers over the counter.",
              "Purchase strong drugs", "Purchase weak drugs"),
             ("I went into the bank.", "I went out of the bank.",
              "Go inside Bank", "Go outside Bank"),
             ("I went into the clinic.", "I went out of the clinic.",
              "Go inside Clinic", "Go outside Clinic"),
             ("The nurse gave a prescription.", "The doctor would not prescribe anything.",
              "examination succeeds", "examination fails")]
    for first, second, first_action, second_action in pairs:
        (a, told_a), (b, told_b) = _mapped(learned, first), _mapped(learned, second)
        assert a != b and (told_a, told_b) == (first_action, second_action)


def test_either_keeps_the_refusal_and_the_roles_are_one_examination(learned):
    assert _mapped(learned, "The GP would not prescribe anything either.") == _mapped(
        learned, "The doctor would not prescribe anything.")
    examined = {_mapped(learned, f"The {role} examined the sore back.")
                for role in ("nurse", "doctor", "GP")}
    assert len(examined) == 1 and examined.pop()[1] == "Get examined"
    assert not learned.clustering.discarded


def _refined(corpus_text: str, events: dict[str, list[str]], discarded: list[str],
             encoder, parser, words):
    corpus = read_stories_text(corpus_text, "<test>", "plain")
    by_id = {s.id: s for s in corpus.sentences()}
    clustering = EventClustering(
        corpus, tuple(LearnedEvent(name, tuple(by_id[i] for i in ids))
                      for name, ids in events.items()),
        tuple(DiscardedSentence(by_id[i], "its cluster is too small") for i in discarded))
    votes = sentence_votes(list(corpus.sentences()), encoder, words,
                           WorldNeeds(compile_world(words.world)), parser.nlp)
    refined = refine_events(clustering, votes, words)
    told = {g.event: g.entry for g in ground_events(refined.events, encoder, words, votes)[0]}
    return {i: (e.name, told[e.name]) for e in refined.events for i in (s.id for s in e.sentences)}


def test_one_sentence_told_apart_leaves_its_event_however_few_its_like(encoder, parser, words):
    """One refusal ("too") among prescriptions given, one purchase over the counter among
    purchases with the prescription, one way out among the ways in: each is too few to be a
    share of its event, and each leaves it, for the event its world's step has."""
    text = "\n\n".join([
        "I went into the clinic.\nThe nurse examined me.\nShe gave me a prescription.\n"
        "I went into the pharmacy.\nI bought the painkillers with the prescription.",
        "He went into the clinic.\nThe doctor examined him.\nShe gave him a prescription.\n"
        "He went into the pharmacy.\nHe bought the painkillers with the prescription.",
        "She went into the clinic.\nThe doctor examined her.\nHe gave her a prescription.\n"
        "She went into the pharmacy.\nShe bought the painkillers with the prescription.",
        "We went into the clinic.\nThe nurse examined us.\nShe gave us a prescription.\n"
        "We went into the pharmacy.\nWe bought the painkillers with the prescription.",
        "I went into the clinic.\nThe doctor examined me.\nHe refused me a prescription.\n"
        "I went into the doctor's office.\nThe GP examined me.\n"
        "She refused me a prescription too.\nI went out of the doctor's office.\n"
        "I went into the pharmacy.\nI bought some painkillers over the counter.",
    ]) + "\n"
    given = ["1.3", "2.3", "3.3", "4.3", "5.6"]
    bought = ["1.5", "2.5", "3.5", "4.5", "5.9"]
    entering = ["1.1", "2.1", "3.1", "4.1", "5.1", "5.4", "5.7", "1.4", "2.4", "3.4", "4.4",
                "5.8"]
    told = _refined(text, {"give": given, "buy": bought, "refuse": ["5.3"],
                           "go into": entering, "examine": ["1.2", "2.2", "3.2", "4.2", "5.2"]},
                    ["5.5"], encoder, parser, words)
    assert told["5.6"][1] == "examination fails" and told["5.6"][0] == told["5.3"][0]
    assert {told[i][1] for i in given[:4]} == {"examination succeeds"}
    assert told["5.9"][1] == "Purchase weak drugs" and told["5.9"][0] != told["1.5"][0]
    assert {told[i][1] for i in bought[:4]} == {"Purchase strong drugs"}
    assert told["5.7"][1] == "Go outside Doctor's office"
    assert told["5.5"] == told["1.2"] and told["1.2"][1] == "Get examined"  # the GP, rescued


def test_a_discarded_sentence_tells_the_step_its_story_tells_nowhere_else(encoder, parser,
                                                                          words):
    """"A physician looked at the rash for a long time." is less near the world's
    examinations than a rescue needs on its own (0.57) and as near going into the doctor's
    office. In a story that tells no other examination it is that story's examination, and
    joins the event; in a story that tells one already it stays discarded."""
    text = "\n\n".join([
        *(f"{who} went into the clinic.\nThe nurse examined {whom}.\n"
          f"The nurse gave {whom} a prescription."
          for who, whom in (("I", "me"), ("She", "her"), ("He", "him"), ("We", "us"))),
        "I went into the clinic.\nA physician looked at the rash for a long time.\n"
        "The nurse gave me a prescription.",
        "She went into the clinic.\nThe nurse examined her.\n"
        "A physician looked at the rash for a long time.\nThe nurse gave her a prescription.",
    ]) + "\n"
    told = _refined(text, {"go into": ["1.1", "2.1", "3.1", "4.1", "5.1", "6.1"],
                           "examine": ["1.2", "2.2", "3.2", "4.2", "6.2"],
                           "give": ["1.3", "2.3", "3.3", "4.3", "5.3", "6.4"]},
                    ["5.2", "6.3"], encoder, parser, words)
    assert told["5.2"] == told["1.2"] and told["1.2"][1] == "Get examined"
    assert "6.3" not in told


def test_a_sentence_near_two_steps_stays_with_its_event(encoder, parser, words):
    """A sentence that is not clearly nearer its own step than its event's keeps its event:
    the margin, not the nearest entry alone, parts them."""
    text = "\n\n".join([*(f"{who} went into the bank.\n{who} took out some cash."
                          for who in ("I", "She", "He", "We")),
                        "I visited the ATM for cash.", "I went to the bank and got cash.",
                        "I got some cash at the bank."]) + "\n"
    told = _refined(text, {"cash": ["1.2", "2.2", "3.2", "4.2", "5.1", "6.1"],
                           "go": ["1.1", "2.1", "3.1", "4.1", "7.1"]}, [], encoder, parser, words)
    assert told["5.1"] == told["6.1"] == told["1.2"] and told["1.2"][1] == "Withdraw money"
    assert told["7.1"] == told["1.1"] and told["1.1"][1] == "Go inside Bank"


def test_roles_are_found_by_grammar_and_kept_where_they_name_a_place(parser):
    """A noun is a person when it is the subject of a verb whose object is a person, or the
    subject of a verb such a person is the subject of; it becomes ``someone`` as a subject or
    object, never as a place or a possessor."""
    texts = ["The nurse examined me.", "The GP examined my knee.", "The chemist gave me pills.",
             "I went to the chemist.", "I left my GP's office.", "The table was free.",
             "The rain stopped."]
    docs = list(parser.nlp.pipe(texts))
    assert find_roles(docs) == {"nurse", "gp", "chemist"}
    assert role_texts(parser.nlp, texts) == [
        "someone examined me.", "someone examined my knee.", "someone gave me pills.",
        "I went to the chemist.", "I left my GP's office.", "The table was free.",
        "The rain stopped."]


def test_roles_are_found_in_the_docs_the_clustering_parsed(parser):
    """The docs a parse kept (by text) give the texts a parse of their own gives, and a
    text told twice is rewritten alike."""
    texts = ["The nurse examined me.", "The GP examined my knee.", "I went to the chemist.",
             "The GP examined my knee.", "The chemist gave me pills."]
    parser.parse(texts[:3], ["1"] * 3)
    assert set(parser.docs) == set(texts[:3])
    assert role_texts(parser.nlp, texts, parsed=parser.docs) \
        == role_texts(parser.nlp, texts) == [
        "someone examined me.", "someone examined my knee.", "I went to the chemist.",
        "someone examined my knee.", "someone gave me pills."]
