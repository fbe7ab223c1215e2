"""What a written sentence is (agents.story_learning.sentence_text) and the numbered format
both ways (agents.story_learning.numbered_format): the normalisation, the rule that refuses
what is not a sentence, and stories that read back exactly as they were written."""

from __future__ import annotations

import unicodedata

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.story_learning.numbered_format import STORY_SEPARATOR, numbered_line
from agents.story_learning.reading import _Splitter, read_stories_text
from agents.story_learning.sentence_text import (
    MIN_WORDS,
    is_letter,
    normalise_sentence,
    normalise_text,
    quoted,
    sentence_problem,
    split_at_sentence_ends,
    words,
)
from study_server.phases.writing.validation import split_sentences


def test_normalising_drops_control_zero_width_and_surrogates_and_keeps_markup():
    assert normalise_text("a\tb\x00c\x1bd\x7fe\x9f<i>f</i>") == "a bcde<i>f</i>"
    assert normalise_text("Cafe\u0301") == "Caf\u00e9"  # NFC
    assert normalise_text("a\ud800b\U0001f600") == "ab\U0001f600"
    assert normalise_text("home\u200b.\u200c\u200d\u2060\ufeff") == "home."
    # dropped before NFC: the mark composes with the letter it was kept from
    assert normalise_text("e\u200b\u0301") == "\u00e9"
    assert normalise_sentence("  Sam \u00a0 woke\u3000up. ") == "Sam woke up."


@settings(max_examples=300, deadline=None)
@given(st.text())
def test_normalising_is_idempotent(text):
    once = normalise_text(text)
    assert normalise_text(once) == once
    assert normalise_sentence(normalise_sentence(text)) == normalise_sentence(text)


@pytest.mark.parametrize(("line", "problem"), [
    (".", "has no letters"),
    ("...!?", "has no letters"),
    ("3 4 5", "has no letters"),
    ("\u3164", "has no letters"),                      # Hangul filler
    ("\u3164 \u115f \u1160 \uffa0", "has no letters"),  # every Hangul filler
    ("\u0301", "has no letters"),                      # a combining mark on nothing
    ("\u0301\u0301 \u0308", "has no letters"),
    ("\u00ad\u034f\u180e\u202e", "has no letters"),    # format and invisible characters
    ("\U0001f600 \U0001f600", "has no letters"),
    ("###", "the story separator of the numbered export"),
    (" ### ", "the story separator of the numbered export"),
    ("a", f"has 1 word; expected a sentence of at least {MIN_WORDS} words"),
    ("Left.", "has 1 word"),
    ("ab\u0301", "has 1 word"),
    ("didn't", "has 1 word"),
])
def test_what_is_not_a_sentence_is_named(line, problem):
    assert problem in sentence_problem(normalise_sentence(line))


@pytest.mark.parametrize("line", [
    "Sam left.", "I paid.", "Sam woke up with a cough.", "Caf\u00e9 au lait was served.",
    "Sam didn't see the X-ray.", "Сэм пошёл домой.", "山田さんは 病院へ行った。",
    "Sam paid 3.50 dollars.", "### Sam went home.", '<script>alert("x")</script> Sam woke up.',
])
def test_sentences_pass(line):
    assert sentence_problem(normalise_sentence(line)) is None


def test_fillers_and_default_ignorables_are_no_letters():
    for filler in ("\u115f", "\u1160", "\u3164", "\uffa0"):
        assert not is_letter(filler)
    assert is_letter("a") and is_letter("\u00e9") and is_letter("\u5c71")
    assert not is_letter("1") and not is_letter("\u0301") and not is_letter(".")


def test_the_letters_that_are_not_letters_are_unicodes_default_ignorables():
    regex = pytest.importorskip("regex")  # an independent table of the property
    every = "".join(chr(i) for i in range(0x110000) if not 0xD800 <= i <= 0xDFFF)
    ignorable = set(regex.findall(r"\p{Default_Ignorable_Code_Point}", every))
    letters = {c for c in every if unicodedata.category(c).startswith("L")}
    assert {c for c in letters if not is_letter(c)} == ignorable & letters
    assert {"\u115f", "\u1160", "\u3164", "\uffa0"} <= ignorable & letters
    assert all(quoted(c)[1] == "\\" for c in ignorable)  # each shown as its code


def test_words():
    assert words("Sam didn't see the X-ray.") == ["Sam", "didn't", "see", "the", "X-ray"]
    assert words("a - b' 'c") == ["a", "b", "c"]
    assert words("Cafe\u0301 open") == ["Cafe\u0301", "open"]
    assert words("\u3164\u3164 3.50") == []


def test_quoted_shows_what_shows_nothing_as_its_code():
    assert quoted("\u3164\u3164") == "'\\u3164\\u3164'"
    assert quoted("\u0301a\u0301") == "'\\u0301a\u0301'"
    assert quoted("a\u200bb") == "'a\\u200bb'"
    assert quoted("x" * 70) == "'" + "x" * 60 + "...'"


@pytest.mark.parametrize("text", [STORY_SEPARATOR, " ### ", "", " Sam left.", "Sam left. ",
                                  "Sam\nleft.", "Sam\u2028left.", "Sam\x85left."])
def test_a_sentence_that_would_not_read_back_is_refused(text):
    with pytest.raises(ValueError, match="sentence 1201"):
        numbered_line(1201, text)


anything = st.text(st.characters(codec="utf-8"), max_size=20)
"""Any text UTF-8 can hold: marks, fillers, format characters, line breaks, ``###``."""
word = st.text(st.characters(categories=("Lu", "Ll", "Lo", "Mn")), min_size=1, max_size=8)
sentence_texts = st.builds(
    lambda head, first, between, second, tail: normalise_sentence(
        f"{head} {first} {between} {second} {tail}"),
    anything, word, anything, word, anything).filter(lambda text: sentence_problem(text) is None)
"""Sentences as the writing phase stores them: two words or more among anything else."""


@settings(max_examples=150, deadline=None)
@given(st.lists(st.lists(sentence_texts, min_size=1, max_size=6), min_size=1, max_size=5))
def test_numbered_stories_read_back_as_written(stories):
    lines = []
    for number, story in enumerate(stories, start=1):
        lines += [numbered_line(number * 100 + index, text)
                  for index, text in enumerate(story, start=1)]
        lines.append(STORY_SEPARATOR)
    corpus = read_stories_text("".join(line + "\n" for line in lines), "<export>", "numbered")
    assert [[s.text for s in story.sentences] for story in corpus.stories] == stories
    assert [[s.id for s in story.sentences] for story in corpus.stories] == [
        [str(n * 100 + i) for i in range(1, len(story) + 1)]
        for n, story in enumerate(stories, start=1)]


SPLIT = [
    "I left home. Then I went to the clinic!",
    "Was it open? Yes. 2 nurses were there.",
    'She said "no." (I left.) Dr. Lee was out.',
    "one line\nanother line",
]


@pytest.mark.parametrize("text", SPLIT)
def test_one_rule_says_where_a_sentence_ends_for_the_writing_phase_and_the_reader(text):
    without_spacy = _Splitter()
    without_spacy.__dict__["_nlp"] = None  # as when the nlp extra is not installed
    rule = split_at_sentence_ends(text)
    assert split_sentences(text) == rule
    if "\n" not in text:  # the reader splits lines before it splits a line's sentences
        assert without_spacy.split(text) == rule
    assert split_at_sentence_ends("Dr. Lee left. I paid.", ("Dr.",)) == ["Dr. Lee left.",
                                                                         "I paid."]
