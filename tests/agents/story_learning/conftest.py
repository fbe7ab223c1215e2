"""Fixtures of the story learner's tests: the real sentence encoder and the shipped world
file's words, loaded once."""

from __future__ import annotations

import pytest

from agents.story_learning.grounding import load_words
from agents.story_learning.sentence_vectors import SentenceEncoder


@pytest.fixture(scope="session")
def encoder():
    return SentenceEncoder()


@pytest.fixture(scope="session")
def words():
    return load_words()
