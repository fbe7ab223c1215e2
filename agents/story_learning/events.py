"""Events learned from sentences: what the clustering stage hands to the ordering stage."""

from __future__ import annotations

from dataclasses import dataclass

from agents.story_learning.written import Sentence, WrittenCorpus

__all__ = ["DiscardedSentence", "EventClustering", "LearnedEvent"]


@dataclass(frozen=True)
class LearnedEvent:
    """One event: a readable name and the sentences that tell it."""

    name: str
    sentences: tuple[Sentence, ...]


@dataclass(frozen=True)
class DiscardedSentence:
    """A sentence that joined no event, and why."""

    sentence: Sentence
    reason: str


@dataclass(frozen=True)
class EventClustering:
    """The events of one corpus and the sentences that were dropped.

    Every sentence of ``corpus`` is in exactly one event or in ``discarded``; event names are
    distinct.
    """

    corpus: WrittenCorpus
    events: tuple[LearnedEvent, ...]
    discarded: tuple[DiscardedSentence, ...]

    def __post_init__(self) -> None:
        names = [event.name for event in self.events]
        if len(set(names)) != len(names):
            doubled = sorted({name for name in names if names.count(name) > 1})
            raise ValueError(f"event names must be distinct; doubled: {doubled!r}")
        placed = [s.id for event in self.events for s in event.sentences]
        placed += [d.sentence.id for d in self.discarded]
        expected = sorted(s.id for s in self.corpus.sentences())
        if sorted(placed) != expected:
            raise ValueError("every sentence of the corpus must be in exactly one event or "
                             f"discarded: {len(placed)} placed, {len(expected)} in the corpus")

    def event_of(self) -> dict[str, str]:
        """Sentence id -> the name of its event (discarded sentences are absent)."""
        return {s.id: event.name for event in self.events for s in event.sentences}

    def sequences(self) -> dict[str, tuple[str, ...]]:
        """Story id -> its events in story order (an event told twice counts once, first)."""
        event_of = self.event_of()
        result: dict[str, tuple[str, ...]] = {}
        for story in self.corpus.stories:
            seen: list[str] = []
            for sentence in story.sentences:
                event = event_of.get(sentence.id)
                if event is not None and event not in seen:
                    seen.append(event)
            result[story.id] = tuple(seen)
        return result
