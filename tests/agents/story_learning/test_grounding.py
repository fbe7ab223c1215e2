"""Events grounded in the world's words by the sentence encoder (agents/story_learning/
grounding.py), on the real encoder and the words of the shipped world file."""

from __future__ import annotations

from pathlib import Path

import pytest

from agents.mapping import OUTCOME_FAILURE, parse_action_label
from agents.story_learning.events import DiscardedSentence, EventClustering, LearnedEvent
from agents.story_learning.grounding import (
    NOTHING,
    ground_events,
    grounded_mapping,
    is_bare,
    load_words,
    neutral_person,
    person_names,
    placed,
    refine_events,
    sentence_votes,
    world_vocabulary,
)
from agents.story_learning.written import Sentence, WrittenCorpus, WrittenStory
from agents.world_file import load_world


def _corpus(stories: list[list[str]]) -> WrittenCorpus:
    return WrittenCorpus(tuple(
        WrittenStory(str(i), tuple(Sentence(f"{i}.{j}", str(i), j, text)
                                   for j, text in enumerate(texts, start=1)))
        for i, texts in enumerate(stories, start=1)), "test")


def _event(name: str, corpus: WrittenCorpus, ids: list[str]) -> LearnedEvent:
    by_id = {s.id: s for s in corpus.sentences()}
    return LearnedEvent(name, tuple(by_id[i] for i in ids))


def test_the_shipped_words_name_every_entry_once(words):
    assert NOTHING in words.names
    assert len(set(words.names)) == len(words.names)
    assert words.triggers[words.names.index("Get examined")] == tuple(
        parse_action_label("Get examined", ["Clinic", "Doctor's office"]))
    assert all(says for says in words.says)


def test_the_words_are_the_world_files_and_follow_another_world():
    """One source of words: the grounding reads the loaded world's sentences, so another world
    brings its own (Bread World has none but its outcomes' words: only ``nothing``)."""
    world = load_world()
    words = load_words(world)
    assert words.says[words.names.index("Go inside Bank")] == tuple(
        world.rules.action("go_inside").says_at)[1][1]
    assert words.says[-1] == world.rules.nothing_says and words.source.endswith("pharmacy.toml")
    assert [n for n, s in zip(words.names, words.shortcuts, strict=True) if s] == [
        "Pick up money", "Pick up strong drugs", "Pick up weak drugs"]
    bread = load_words(load_world(Path(__file__).parents[1] / "data" / "worlds" / "tiny.toml"))
    assert bread.names == (NOTHING,) and bread.says == ((),)


def test_the_direction_of_a_movement_comes_from_what_the_sentences_say(encoder, words):
    corpus = _corpus([["I went to the bank.", "I walked out of the bank.", "It was sunny."],
                      ["She stopped by the bank.", "She left the bank.", "She felt tired."]])
    events = (_event("a", corpus, ["1.1", "2.1"]), _event("b", corpus, ["1.2", "2.2"]),
              _event("c", corpus, ["1.3", "2.3"]))
    groundings, mapping = ground_events(events, encoder, words)
    assert [g.entry for g in groundings] == ["Go inside Bank", "Go outside Bank", NOTHING]
    assert mapping.removed == ("c",)
    assert groundings[0].margin == 1.0


def test_an_event_told_as_two_actions_is_split_and_one_action_s_events_are_merged(
        encoder, words):
    corpus = _corpus([
        ["I bought the strong painkillers with my prescription.", "A nurse examined me."],
        ["She paid for the prescription pills.", "The doctor examined her back."],
        ["He filled his prescription at the counter.", "A physician checked his knee."],
        ["I bought some weak pills over the counter.", "The doctor looked at my shoulder."],
        ["She bought a mild painkiller off the shelf.", "A physician examined me."],
        ["He paid for some over-the-counter pain relief.", "It was raining."],
    ])
    purchases = _event("buy", corpus, ["1.1", "2.1", "3.1", "4.1", "5.1", "6.1"])
    first = _event("examine", corpus, ["1.2", "2.2", "3.2"])
    second = _event("look at", corpus, ["4.2"])
    clustering = EventClustering(corpus, (purchases, first, second), (
        DiscardedSentence(corpus.stories[4].sentences[1], "its cluster is too small"),
        DiscardedSentence(corpus.stories[5].sentences[1], "its cluster is too small")))
    votes = sentence_votes(list(corpus.sentences()), encoder, words)
    refined = refine_events(clustering, votes, words)
    grounded = {g.entry: g.event for g in ground_events(refined.events, encoder, words,
                                                        votes)[0]}
    assert {"Purchase strong drugs", "Purchase weak drugs", "Get examined"} <= set(grounded)
    examination = next(e for e in refined.events if e.name == grounded["Get examined"])
    assert {s.id for s in examination.sentences} == {"1.2", "2.2", "3.2", "4.2", "5.2"}
    assert [d.sentence.id for d in refined.discarded] == ["6.2"]  # nothing: stays out


def test_the_steps_no_story_tells_are_named(encoder, words):
    corpus = _corpus([["I went to the pharmacy.", "The doctor would not prescribe anything."],
                      ["She walked into the drugstore.", "He refused to write a script."]])
    events = (_event("go", corpus, ["1.1", "2.1"]), _event("no", corpus, ["1.2", "2.2"]))
    proposed = grounded_mapping(events, encoder, words)
    assert proposed.mapping.triggers["no"][0].trigger == OUTCOME_FAILURE
    assert "Get examined" in proposed.untold and "Go inside Bank" in proposed.untold
    assert "Withdraw money" in proposed.untold and "Go inside Pharmacy" not in proposed.untold
    assert not any(step.startswith(("Go outside", "Pick up")) for step in proposed.untold)
    # the refusal is told, but never its examination: no story tells it as the world has it
    assert "examination fails" in proposed.untold


def test_an_outcome_is_told_only_with_its_action(encoder, words):
    corpus = _corpus([["I went to the clinic.", "A nurse examined me.",
                       "She would not prescribe anything."],
                      ["He walked into the clinic.", "The doctor examined him.",
                       "The doctor refused to write a prescription."]])
    events = (_event("go", corpus, ["1.1", "2.1"]), _event("exam", corpus, ["1.2", "2.2"]),
              _event("no", corpus, ["1.3", "2.3"]))
    proposed = grounded_mapping(events, encoder, words)
    assert "Get examined" not in proposed.untold
    assert "examination fails" not in proposed.untold
    assert "examination succeeds" in proposed.untold


def test_a_bare_sentence_says_one_thing_beyond_who_does_it():
    assert is_bare("I left.") and is_bare("Then Maria headed out.") and is_bare("Left.")
    assert not is_bare("I left the bank.") and not is_bare("I went to urgent care.")
    assert placed("I left.", "the bank") == "I left the bank."


def test_a_bare_leaving_is_leaving_the_place_the_story_is_in(encoder, words, needs):
    """"I left." tells which building only through its story: where the votes so far took
    the teller."""
    corpus = _corpus([["I went to the bank.", "I took out some cash.", "I left."],
                      ["I went to the clinic.", "A nurse examined me.", "I left."],
                      ["I walked to the pharmacy.", "I bought the pills.", "I left."]])
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs)
    told = {i: words.names[e] for i, e in votes.entry.items()}
    assert [told["1.3"], told["2.3"], told["3.3"]] == [
        "Go outside Bank", "Go outside Clinic", "Go outside Pharmacy"]


def test_the_parts_of_a_split_event_get_names_no_other_event_has(encoder, words, needs):
    """Going into the bank and leaving it, clustered as one event "go", are split in two;
    the second part is not named "go 2" when another event already is."""
    corpus = _corpus([["I went into the bank.", "I took out some cash.", "I left the bank.",
                       "A nurse examined me."] for _ in range(4)])
    clustering = EventClustering(corpus, (
        _event("go", corpus, [f"{i}.{j}" for i in range(1, 5) for j in (1, 3)]),
        _event("go 2", corpus, [f"{i}.2" for i in range(1, 5)]),
        _event("examine", corpus, [f"{i}.4" for i in range(1, 5)])), ())
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs)
    names = [e.name for e in refine_events(clustering, votes, words).events]
    assert len(names) == 4 and len(set(names)) == 4 and "go 2" in names


def test_a_sentence_near_no_step_takes_the_teller_nowhere(encoder, words, needs):
    """An aside near no step of the world votes nothing, and the story goes on from where
    it was: "He left the hoose." after it still leaves the house (read as moved by the
    aside's faint nearest step, the teller was elsewhere, and it went into the house)."""
    corpus = _corpus([["Shug fae the pub had a belter of a toothache.", "He left the hoose."]])
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs)
    told = {i: words.names[e] for i, e in votes.entry.items()}
    assert told == {"1.1": NOTHING, "1.2": "Go outside House"}


def test_a_sentence_nearest_going_in_is_never_read_as_leaving(encoder, words, needs):
    """At home, where one cannot go in, an aside nearest going home is not read as leaving
    the house: so read, it took the teller out, and the story's leaving went back in."""
    corpus = _corpus([
        ["Her daughter got home late with a toothache.", "She lef her house Tuesday."],
        ["My husband got home from work with a sore tooth.", "He lef the house at nine."],
    ])
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs)
    told = {i: words.names[e] for i, e in votes.entry.items()}
    assert told["1.1"] != "Go outside House" and told["2.1"] != "Go outside House"
    assert told["1.2"] == told["2.2"] == "Go outside House"


def test_the_world_tells_two_purchases_apart_by_one_value_alone(words):
    """Buying strong drugs and buying weak ones set ``drug`` to a different name and do the
    same otherwise; withdrawing money and picking it up do the same; going in and going out
    are of two kinds."""
    world = load_world()
    action = world.rules.action
    assert action("purchase_strong_drugs").told_apart_from(action("purchase_weak_drugs")) == (
        "strong", "weak")
    assert action("withdraw_money").told_apart_from(action("pick_up_money")) is None
    assert action("go_inside").told_apart_from(action("go_outside")) is None
    strong, weak = (words.names.index(f"Purchase {kind} drugs") for kind in ("strong", "weak"))
    assert words.alike == ((strong, weak, frozenset({"strong"}), frozenset({"weak"})),)


def test_a_purchase_is_of_the_kind_it_names_or_else_of_what_the_story_holds(
        encoder, words, needs, spacy_parser):
    """"I bought the strong pills." is nearer the world's sentence of buying over-the-counter
    pills than any of buying strong drugs, and tells the strong purchase; one that names the
    weaker pills is the weak purchase, even with a prescription in hand; one that names
    neither kind is the strong one after a prescription and the weak one after two
    refusals."""
    given = ["I went to the clinic.", "The nurse examined me.", "She gave me a prescription.",
             "I went to the bank.", "I took out some cash.", "I went to the pharmacy."]
    refused = ["I went to the clinic.", "The nurse refused to give me a prescription.",
               "I went to the doctor's office.", "The doctor refused to prescribe anything.",
               "I went to the bank.", "I took out some cash.", "I went to the pharmacy."]
    bought = ["I bought the strong pills.", "I bought the weaker pills.", "He bought the tablets."]
    corpus = _corpus([given + [bought[0]], given + [bought[2]], given + [bought[1]],
                      refused + [bought[1]], refused + [bought[2]]])
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs, spacy_parser.nlp)
    told = [words.names[votes.entry[i]] for i in ("1.7", "2.7", "3.7", "4.8", "5.8")]
    assert told == ["Purchase strong drugs", "Purchase strong drugs", "Purchase weak drugs",
                    "Purchase weak drugs", "Purchase weak drugs"]


def test_a_greeting_is_no_step_wherever_it_is_written(encoder, words, needs):
    """"Dear Lucy," says no more than "I left." does, but alone it is near no step of the
    world: at home it is not read as leaving the house (so read, the teller was outside, and
    the story's own leaving went back in)."""
    corpus = _corpus([["Dear Lucy,", "I leave home at nine.", "I go to bank first."],
                      ["Hi Emma!", "I leave home after breakfast.", "I go to the clinic."],
                      ["I left.", "I went to the bank."]])
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs)
    told = {i: words.names[e] for i, e in votes.entry.items()}
    assert told["1.1"] == told["2.1"] == NOTHING
    assert told["1.2"] == told["2.2"] == told["3.1"] == "Go outside House"
    assert "3.1" in votes.placed and "1.1" not in votes.placed


def test_a_clearer_telling_overrules_the_weaker_step_before_it(encoder, words, needs,
                                                              spacy_parser):
    """A greeting can be nearest a step by a little: so read, "So, Tomek, story of my
    Friday." took the teller out of the house, and "I leave house early, ..." after it, the
    world not allowing a second leaving, was going into the house; "Tomek, listen what
    happen to me yesterday." took the teller into the doctor's office. The clearer leaving
    overrules the step before it, which reads as nothing. A sentence the story reads as
    another step it fits ("The doctor twisted it this way and that." after going into the
    doctor's office, an examination) overrules nothing, however near going in it is."""
    corpus = _corpus([
        ["So, Tomek, story of my Friday.", "I leave house early, back like plank of wood.",
         "I go to urgent care first."],
        ["Tomek, listen what happen to me yesterday.",
         "I go out from house at eight, knee on fire.", "First bank, then chemist."],
        ["Ah left the hoose.", "Went tae the doctor's first, cause it's just round the corner.",
         "The doctor twisted it this way and that."]])
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs, spacy_parser.nlp)
    told = {i: words.names[e] for i, e in votes.entry.items()}
    assert told["1.1"] == told["2.1"] == NOTHING
    assert told["1.2"] == told["2.2"] == "Go outside House"
    assert told["3.2"] == "Go inside Doctor's office" and told["3.3"] == "Get examined"


def test_once_the_errand_is_over_the_world_does_nothing_more(encoder, words, needs):
    """A story that goes on after its teller is home with the drugs (the world's goal) tells
    no step of the world there: the same sentence that leaves the house before the end, or
    at home without the drugs, is ``nothing`` after it, and the world allows no step."""
    errand = ["I left the house.", "I went to the clinic.", "A nurse examined me.",
              "She gave me a prescription.", "I went to the bank.", "I took out some cash.",
              "I went to the pharmacy.", "I bought the strong painkillers.", "I went home."]
    corpus = _corpus([["I left the house again.", *errand[1:]],
                      [*errand, "I left the house again."],
                      [*errand[:6], "I went home.", "I left the house again."]])
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs)
    told = {i: words.names[e] for i, e in votes.entry.items()}
    assert told["1.1"] == told["3.8"] == "Go outside House"
    assert told["2.9"] == "Go inside House" and told["2.10"] == NOTHING
    assert votes.ruled_out["2.10"] == frozenset(range(len(words.names) - 1)) - {
        i for i, shortcut in enumerate(words.shortcuts) if shortcut}


def test_a_bare_sentence_clustered_with_another_step_joins_its_place_s_event(
        encoder, words, needs):
    """The clustering reads "He left." by its words alone and puts it with going home; read
    where its story is, it joins leaving the bank, though it is too few to split off. So does
    one that says it left the bank, clearly nearer that than going home (the margin)."""
    corpus = _corpus([
        ["I went to the bank.", "I took out cash.", "I left the bank.", "I went home."],
        ["She went to the bank.", "She withdrew money.", "She left the bank.", "She went home."],
        ["He went to the bank.", "He got cash.", "He left.", "He walked home."],
        ["I went to the bank.", "I took out cash and left the bank.", "I went home."],
    ])
    clustering = EventClustering(corpus, (
        _event("go to bank", corpus, ["1.1", "2.1", "3.1", "4.1"]),
        _event("take out cash", corpus, ["1.2", "2.2", "3.2"]),
        _event("leave bank", corpus, ["1.3", "2.3"]),
        _event("go home", corpus, ["1.4", "2.4", "3.3", "3.4", "4.2", "4.3"])), ())
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs)
    refined = {e.name: {s.id for s in e.sentences}
               for e in refine_events(clustering, votes, words).events}
    assert votes.placed == {"3.3"}
    assert refined["leave bank"] == {"1.3", "2.3", "3.3", "4.2"}
    assert refined["go home"] == {"1.4", "2.4", "3.4", "4.3"}


def test_a_corpus_s_names_are_persons_as_pronouns_are(encoder, words):
    """Who does a step is not what step it is: "Ada withdraw cash." votes as "She withdraw
    cash." does. A name opens a sentence and is written inside one, never in lower case;
    "Then" and "Eventually" only open sentences, "The" is also written "the", and a place
    never opens one."""
    named = _corpus([["Ada go to the bank.", "Ada withdraw some cash.", "Then Ada go home."],
                     ["Ben tell Ada about Walgreens.", "Ben take out money at the bank.",
                      "Eventually he went to Walgreens.", "The pharmacist sold Ben's pills."]])
    assert person_names(list(named.sentences())) == {"Ada", "Ben"}
    assert neutral_person("Ben's pills, Ada's cash.", frozenset({"Ada", "Ben"})) == (
        "the pills, the cash.")
    told = _corpus([["She go to the bank.", "She withdraw some cash.", "Then she go home."],
                    ["He tell him about Walgreens.", "He take out money at the bank.",
                     "Eventually he went to Walgreens.", "The pharmacist sold his pills."]])
    by_name = sentence_votes(list(named.sentences()), encoder, words)
    by_pronoun = sentence_votes(list(told.sentences()), encoder, words)
    assert by_name.entry == by_pronoun.entry
    assert by_name.cosine == pytest.approx(by_pronoun.cosine)


def test_a_word_of_the_world_s_sentences_is_no_person_s_name(encoder, spacy_parser, words,
                                                             needs):
    """A to-do list writes "Home by noon." and "[x] Home." and never "home": by the corpus
    alone "Home" is a name, and made ``someone``, "Home." would vote as "Someone." does (for
    going into the doctor's office, once the roles are read). The world's own sentences of
    going home say "home": it is a place."""
    ticked = _corpus([["Bank.", "Withdrew cash - check.", "Pharmacy.", "Pills bought.",
                       "Home by noon."],
                      ["Clinic at 9.", "Examined.", "Pharmacy.", "Paid.", "[x] Home."],
                      ["Bank.", "Cash.", "Pharmacy.", "Strong painkillers - done.", "Home."]])
    sentences = list(ticked.sentences())
    assert person_names(sentences) == {"Home"}  # the corpus alone
    assert person_names(sentences, world_vocabulary(words)) == frozenset()
    votes = sentence_votes(sentences, encoder, words, needs, spacy_parser.nlp)
    assert [words.names[votes.entry[f"{i}.5"]] for i in (1, 2, 3)] == ["Go inside House"] * 3


def test_a_sentence_told_at_a_building_it_names_is_read_there(encoder, words, needs):
    """A story that skips going into the pharmacy and says where it is ("At the pharmacy,
    ...") is read there: right after the doctor's prescription, its purchase is no second
    prescription (the doctor's office, where the story had the teller, would allow one, and
    its going in is nearer still), and the world allows no prescription there; then leaving
    the pharmacy is leaving the pharmacy, not going in."""
    corpus = _corpus([["I left the house.", "I took out cash at the bank.",
                       "I went to my doctor's office.", "The doctor examined my knee.",
                       "She wrote me a prescription.", "At the pharmacy I pay for my medication.",
                       "I walked out of the pharmacy.", "I went home."]])
    votes = sentence_votes(list(corpus.sentences()), encoder, words, needs)
    told = {i: words.names[e] for i, e in votes.entry.items()}
    assert told["1.5"] == "examination succeeds"
    assert told["1.6"] == "Purchase strong drugs" and told["1.7"] == "Go outside Pharmacy"
    prescription = words.names.index("examination succeeds")
    assert prescription in votes.ruled_out["1.6"]
