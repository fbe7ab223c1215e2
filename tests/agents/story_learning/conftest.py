"""Fixtures of the story learner's tests: the real sentence encoder, spaCy's parser, and the
shipped world file's words and preconditions, loaded once."""

from __future__ import annotations

import pytest

from agents.rules import pharmacy_world
from agents.story_learning.grounding import load_words
from agents.story_learning.parsing import load_parser
from agents.story_learning.sentence_vectors import SentenceEncoder
from agents.story_learning.world_needs import WorldNeeds
from agents.world_tables import compile_world


@pytest.fixture(scope="session")
def encoder():
    return SentenceEncoder()


@pytest.fixture(scope="session")
def words():
    return load_words()


@pytest.fixture(scope="session")
def spacy_parser():
    return load_parser("spacy")


@pytest.fixture(scope="session")
def needs():
    return WorldNeeds(compile_world(pharmacy_world()))
