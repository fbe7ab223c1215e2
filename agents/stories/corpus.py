"""The clean story corpus: generated from the plot graph, stored one story per line.

File format (JSON Lines, ``agents/data/stories.jsonl``): each line is one story,
``{"story": 1, "ordering": "leave_house > clinic_success > ...", "events": [["Leave House",
"I left my house."], ...]}``; only ``events`` is needed to read a file. Identical stories
told by several storytellers appear once per storyteller.
"""

from __future__ import annotations

import json
import random
from collections.abc import Iterable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from agents.mapping import load_mapping
from agents.stories.plot_graph import PlotGraph
from agents.text_files import read_text

__all__ = [
    "Story",
    "StoryEvent",
    "default_corpus_path",
    "generate_corpus",
    "load_corpus",
    "write_corpus",
]


@dataclass(frozen=True)
class StoryEvent:
    """One event of a story: its canonical name and the sentence the storyteller wrote."""

    event: str
    sentence: str


@dataclass(frozen=True)
class Story:
    """An ordered list of events."""

    events: tuple[StoryEvent, ...]
    ordering: str = ""
    """The plot-graph ordering it tells (empty for stories from elsewhere)."""

    @property
    def names(self) -> tuple[str, ...]:
        """The canonical event names, in order."""
        return tuple(e.event for e in self.events)


def default_corpus_path() -> Path:
    """The clean corpus of the paper's case study, shipped with the package."""
    return Path(str(resources.files("agents") / "data" / "stories.jsonl"))


def generate_corpus(graph: PlotGraph) -> list[Story]:
    """One story per storyteller of every telling, deterministically (the graph's seed).

    Of a telling's storytellers, ``round(fully_told_share * n)`` tell every event; each of
    the rest skips each optional event with probability
    ``skip_share / (1 - fully_told_share)``.
    """
    rng = random.Random(graph.seed)
    skip = graph.skip_share / (1.0 - graph.fully_told_share) if graph.skip_share else 0.0
    stories = []
    for telling in graph.tellings:
        events = graph.events_of(telling.order)
        label = " > ".join(telling.order)
        fully_told = round(graph.fully_told_share * telling.storytellers)
        for teller in range(telling.storytellers):
            kept = [
                StoryEvent(e, s) for e, s in events
                if teller < fully_told or e not in graph.optional_events or rng.random() >= skip
            ]
            stories.append(Story(tuple(kept), label))
    return stories


def write_corpus(stories: Iterable[Story], path: str | Path) -> None:
    """Write stories as JSON Lines, one story per line."""
    lines = [
        json.dumps({"story": i, "ordering": story.ordering,
                    "events": [[e.event, e.sentence] for e in story.events]},
                   ensure_ascii=False)
        for i, story in enumerate(stories, start=1)
    ]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def load_corpus(path: str | Path | None = None,
                vocabulary: Iterable[str] | None = None, any_event: bool = False) -> list[Story]:
    """Read a story file; refuse a malformed line, an empty story or an unknown event.

    ``vocabulary`` is the set of known canonical events (default: the events of the
    shipped event-to-action mapping); ``any_event`` accepts every event name instead.
    """
    path = Path(path) if path is not None else default_corpus_path()
    if vocabulary is None and not any_event:
        vocabulary = load_mapping().vocabulary
    known = set(vocabulary or ())
    stories = []
    for number, line in enumerate(read_text(path).splitlines(), start=1):
        if not line.strip():
            continue
        where = f"{path}: line {number}"
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            raise ValueError(f"{where}: not a JSON object ({error.msg})") from None
        events = record.get("events") if isinstance(record, dict) else None
        if not isinstance(events, list):
            raise ValueError(f"{where}: expected an object with an \"events\" list, "
                             f"got {line[:80]!r}")
        if not events:
            raise ValueError(f"{where}: the story is empty")
        parsed = []
        for i, item in enumerate(events, start=1):
            if isinstance(item, str):
                item = [item, ""]
            if not (isinstance(item, list) and len(item) == 2 and all(isinstance(x, str)
                                                                       for x in item)):
                raise ValueError(f"{where}: event {i} must be \"Event\" or "
                                 f"[\"Event\", \"sentence\"], got {item!r}")
            if not any_event and item[0] not in known:
                raise ValueError(f"{where}: event {i} {item[0]!r} is not a known event; "
                                 f"expected one of {sorted(known)}")
            parsed.append(StoryEvent(item[0], item[1]))
        stories.append(Story(tuple(parsed), str(record.get("ordering", ""))))
    if not stories:
        raise ValueError(f"{path}: the file holds no stories")
    return stories
