"""The three lists of words that say nothing of an event live in one module, built from each
other, and each keeps what its reader needs."""

from __future__ import annotations

from agents.stop_words import EVENT_STOP_WORDS, LIGHT_WORDS, MATCHER_STOP_WORDS
from agents.story_learning import action_matching, parsing
from agents.word_vectors import STOP_WORDS, tokenize


def test_the_readers_use_the_one_module_s_lists():
    assert STOP_WORDS is MATCHER_STOP_WORDS
    assert action_matching.LIGHT_WORDS is LIGHT_WORDS
    assert parsing._STOP_WORDS is EVENT_STOP_WORDS


def test_each_list_keeps_what_its_reader_needs():
    assert MATCHER_STOP_WORDS < LIGHT_WORDS and MATCHER_STOP_WORDS < EVENT_STOP_WORDS
    for kept in ("not", "up"):  # Not Receive Prescription, Pick up
        assert kept not in LIGHT_WORDS
    assert tokenize("Not receive the prescription") == ["not", "receive", "prescription"]
    assert tokenize("Pick up strong drugs") == ["pick", "up", "strong", "drugs"]
    assert {"not", "up", "he", "was"} <= EVENT_STOP_WORDS  # the parse keeps negation apart
    assert {"go", "get", "s"} <= LIGHT_WORDS - MATCHER_STOP_WORDS
