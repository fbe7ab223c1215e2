"""Stories as they were written: stories of sentences, each with the id its author's file gave."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

__all__ = ["Sentence", "WrittenCorpus", "WrittenStory"]


@dataclass(frozen=True)
class Sentence:
    """One sentence of one story, as written."""

    id: str
    """The sentence's id: as given by the file (numbered format) or made as ``<story>.<n>``."""
    story: str
    """The id of the story it belongs to."""
    position: int
    """0-based place of the sentence in its story."""
    text: str


@dataclass(frozen=True)
class WrittenStory:
    """One story: its id and its sentences in the order written."""

    id: str
    sentences: tuple[Sentence, ...]


@dataclass(frozen=True)
class WrittenCorpus:
    """Every story of one file, in the file's order."""

    stories: tuple[WrittenStory, ...]
    source: str
    """Where the stories came from (a path, or a name such as ``<pasted text>``)."""

    def sentences(self) -> Iterator[Sentence]:
        """Every sentence of every story, in order."""
        for story in self.stories:
            yield from story.sentences

    @property
    def sentence_count(self) -> int:
        """How many sentences the corpus holds."""
        return sum(len(story.sentences) for story in self.stories)
