"""An event clustering whose events are already known: a clean corpus (``stories.jsonl``)
read as written stories, each sentence in the event its line names.

For checking the later stages on a corpus whose plot graph is known, and for starting a
learning run from a hand-made corpus.
"""

from __future__ import annotations

from collections.abc import Sequence

from agents.stories.corpus import Story
from agents.story_learning.events import EventClustering, LearnedEvent
from agents.story_learning.written import Sentence, WrittenCorpus, WrittenStory

__all__ = ["clustering_of_corpus"]


def clustering_of_corpus(stories: Sequence[Story], source: str = "<clean corpus>"
                         ) -> EventClustering:
    """Story ``i`` (from 1) becomes written story ``"i"``, its ``j``-th event the sentence
    ``"i.j"``; the events are the corpus's event names, in order of first appearance."""
    written, members = [], {}
    for i, story in enumerate(stories, start=1):
        sentences = tuple(Sentence(f"{i}.{j}", str(i), j - 1, e.sentence)
                          for j, e in enumerate(story.events, start=1))
        written.append(WrittenStory(str(i), sentences))
        for sentence, event in zip(sentences, story.events, strict=True):
            members.setdefault(event.event, []).append(sentence)
    corpus = WrittenCorpus(tuple(written), source)
    events = tuple(LearnedEvent(name, tuple(s)) for name, s in members.items())
    return EventClustering(corpus, events, ())
