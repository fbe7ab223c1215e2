"""From a project's state to everything derived from it, stage by stage, each stage cached
on exactly its inputs, so that an edit re-learns only what depends on it.

Stages: reading the stories (a corpus) -> events (the clustering, or the events a clean
corpus already names) -> the researcher's event edits -> the plot graph and the clean
corpus it allows -> the trajectory tree; the events -> the matcher's proposals -> the
mapping chosen; tree and mapping -> what the agent will do (:mod:`.behaviour`).

The free-text stages come from :mod:`agents.story_learning` (reading, clustering, ordering,
drawing, action matching). Where a stage's module is not installed, a stated fallback runs:
a clean corpus (events known) needs no reading or clustering; without the ordering stage
every story counts as clean and no graph is drawn; without the matcher, an event is proposed
the hand-made mapping's action when it carries a hand-made event's name.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import threading
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from agents.story_learning.events import DiscardedSentence, EventClustering, LearnedEvent
from agents.story_learning.written import Sentence, WrittenCorpus, WrittenStory
from agents.tree import TrajectoryTree
from study_server.workbench.event_edits import EditError, apply_event_edit
from study_server.workbench.mapping_choice import (
    choice_mapping,
    handmade_labels,
    stealing_labels,
)

__all__ = [
    "DEFAULT_MIN_EVENT_SIZE",
    "Learned",
    "StageCache",
    "StoryError",
    "Workbench",
    "pipeline_modules",
    "story_sequences",
]

DEFAULT_MIN_EVENT_SIZE = 3
"""Events with fewer sentences are discarded, when the clustering stage has no default."""


class StoryError(ValueError):
    """Stories that cannot be read, with the line (1-based, or None) where it went wrong."""

    def __init__(self, message: str, line: int | None = None) -> None:
        super().__init__(message)
        self.line = line


def _optional(name: str):
    """The module ``agents.story_learning.<name>``, or None when it is not installed."""
    full = f"agents.story_learning.{name}"
    try:
        return importlib.import_module(full)
    except ModuleNotFoundError as error:
        if error.name in (full, "agents.story_learning"):
            return None
        raise


def pipeline_modules() -> dict[str, bool]:
    """Which stages of the free-text pipeline are installed."""
    return {name: _optional(name) is not None
            for name in ("reading", "clustering", "ordering", "drawing", "action_matching")}


class RememberingParser:
    """A sentence parser that parses each (sentence, story) once: the corpus is parsed for
    the clustering, and the matcher's event texts reuse those parses after every edit."""

    def __init__(self, parser) -> None:
        self.parser = parser
        self._known: dict[tuple[str, str], Any] = {}

    def remember(self, texts, stories, features) -> None:
        """Keep parses made elsewhere (texts as the parser normalises them)."""
        for text, story, feature in zip(texts, stories, features, strict=True):
            self._known[(" ".join(text.split()), story)] = feature

    def parse(self, texts, stories) -> list:
        """The features of each text, parsing only those not seen before."""
        keys = [(t, s) for t, s in zip(texts, stories, strict=True)]
        missing = [k for k in dict.fromkeys(keys) if k not in self._known]
        if missing:
            found = self.parser.parse([t for t, _ in missing], [s for _, s in missing])
            self._known.update(zip(missing, found, strict=True))
        return [self._known[k] for k in keys]


def _digest(*parts: Any) -> str:
    text = json.dumps(parts, sort_keys=True, default=str, ensure_ascii=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:24]


class StageCache:
    """A bounded least-recently-used cache of stage results, safe across threads."""

    def __init__(self, size: int = 64) -> None:
        self._size = size
        self._items: OrderedDict[tuple, Any] = OrderedDict()
        self._lock = threading.Lock()
        self.misses: list[str] = []
        """The stages computed (not found), most recent last: shows what an edit re-learnt."""

    def get(self, stage: str, key: str, make: Callable[[], Any]) -> Any:
        """The result of ``stage`` for ``key``, made once."""
        with self._lock:
            if (stage, key) in self._items:
                self._items.move_to_end((stage, key))
                return self._items[(stage, key)]
        value = make()
        with self._lock:
            self.misses.append(stage)
            del self.misses[:-200]
            self._items[(stage, key)] = value
            while len(self._items) > self._size:
                self._items.popitem(last=False)
        return value


# -- reading ----------------------------------------------------------------------------
def _read_clean(text: str, source: str) -> tuple[WrittenCorpus, dict[str, str]]:
    """A clean corpus (``{"events": [[event, sentence], ...]}`` per line): events known."""
    stories, known = [], {}
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            raise StoryError(f"{source}, line {number}: not JSON ({error.msg})", number) from None
        events = record.get("events") if isinstance(record, dict) else None
        if (not isinstance(events, list) or not events
                or not all(isinstance(e, list) and len(e) == 2 for e in events)):
            raise StoryError(f"{source}, line {number}: expected {{\"events\": [[event, "
                             f"sentence], ...]}}, got {line[:60]!r}", number)
        story = str(record.get("story", number))
        sentences = []
        for position, (event, sentence) in enumerate(events):
            sid = f"{story}.{position + 1}"
            sentences.append(Sentence(sid, story, position, str(sentence)))
            known[sid] = str(event)
        stories.append(WrittenStory(story, tuple(sentences)))
    if not stories:
        raise StoryError(f"{source}: no stories; expected one JSON object per line", None)
    ids = [s.id for s in stories]
    if len(set(ids)) != len(ids):
        doubled = sorted({i for i in ids if ids.count(i) > 1})[:5]
        raise StoryError(f"{source}: story ids {doubled!r} are used twice; expected distinct "
                         "ids", None)
    return WrittenCorpus(tuple(stories), source), known


def _looks_clean(text: str) -> bool:
    first = next((line for line in text.splitlines() if line.strip()), "")
    try:
        record = json.loads(first)
    except json.JSONDecodeError:
        return False
    return isinstance(record, dict) and "events" in record


def read_written(text: str, fmt: str, source: str) -> tuple[WrittenCorpus, dict[str, str] | None]:
    """The corpus, and sentence id -> event when the format names the events."""
    if fmt == "clean" or (fmt in ("auto", "jsonl") and _looks_clean(text)):
        return _read_clean(text, source)
    reading = _optional("reading")
    if reading is None:
        raise StoryError(f"{source}: reading free text needs agents.story_learning.reading, "
                         "which is not installed here; upload a clean corpus "
                         "(stories.jsonl, events named) instead", None)
    try:
        return reading.read_stories_text(text, source, format=fmt), None
    except reading.StoryFormatError as error:
        raise StoryError(str(error), getattr(error, "line", None)) from None


def _known_clustering(corpus: WrittenCorpus, known: Mapping[str, str],
                      min_size: int) -> EventClustering:
    members: dict[str, list[Sentence]] = {}
    for sentence in corpus.sentences():
        members.setdefault(known[sentence.id], []).append(sentence)
    events, discarded = [], []
    for name, sentences in members.items():
        if len(sentences) >= min_size:
            events.append(LearnedEvent(name, tuple(sentences)))
        else:
            discarded += [DiscardedSentence(s, f"its event {name!r} has {len(sentences)} "
                                               f"sentences, fewer than {min_size}")
                          for s in sentences]
    return EventClustering(corpus, tuple(events), tuple(discarded))


@dataclass(frozen=True)
class Learned:
    """Everything derived from one project state."""

    corpus: WrittenCorpus
    clustering: EventClustering
    """The events after the researcher's edits."""
    edit_errors: tuple[tuple[int, str], ...]
    """(index of an event edit, why it no longer applies), for edits that were skipped."""
    thresholds: dict[str, Any]
    """The thresholds in effect (the state's, else the pipeline's defaults)."""
    clean_sequences: tuple[tuple[str, ...], ...]
    """The clean corpus: each story the plot graph allows, as its events."""
    graph_svg: str | None
    graph_toml: str | None
    graph_note: str
    proposals: dict[str, list[dict[str, Any]]]
    """Event -> the matcher's candidates ``{label, cosine, confidence, chosen}``."""
    choices: dict[str, list[str]]
    """Event -> the labels in effect (the researcher's choice, else the proposal)."""
    chosen_by: dict[str, str]
    """Event -> ``researcher`` or ``matcher``."""
    keys: dict[str, str] = field(default_factory=dict)
    """Stage -> cache key (what the result depends on)."""

    @cached_property
    def full_tree(self) -> TrajectoryTree:
        """The tree of the clean corpus, before removing unmapped events."""
        return TrajectoryTree.from_stories(self.clean_sequences)

    @property
    def removed_events(self) -> list[str]:
        """Events of the tree that map to no action: removed from it (paper 6.1)."""
        return sorted(e for e in self.full_tree.importance if not self.choices.get(e))

    def stealing_warnings(self) -> dict[str, str]:
        """Removed events whose removal is known to invite stealing, with the warning."""
        risky = stealing_labels()
        out = {}
        for event in self.removed_events:
            best = self.proposals.get(event, ())[:1]
            known = {p["label"] for p in best} & risky
            if known:
                out[event] = (f"maps to no action, but it is the story's {sorted(known)[0]!r}:"
                              " without it in the tree the paper's agent steals")
        return out


def _thresholds(state: Mapping[str, Any]) -> dict[str, Any]:
    given = dict(state.get("thresholds") or {})
    clustering, ordering = _optional("clustering"), _optional("ordering")
    out: dict[str, Any] = {"min_event_size": DEFAULT_MIN_EVENT_SIZE}
    if clustering is not None:
        out["min_event_size"] = clustering.ClusteringConfig().min_event_size
    if ordering is not None:
        defaults = ordering.OrderingConfig()
        out["precedence_confidence"] = defaults.precedence_confidence
        out["exclusion_threshold"] = defaults.exclusion_threshold
    out.update(given)
    return out


class Workbench:
    """The derivation of project states, with the stages' cache and the world's tables."""

    def __init__(self, cache_size: int = 64) -> None:
        self.cache = StageCache(cache_size)
        self._lock = threading.Lock()
        self._judge = None
        self._parser = None
        self._needs = None

    def parser(self):
        """The sentence parser of the clustering stage (spaCy when installed), loaded once."""
        with self._lock:
            if self._parser is None:
                self._parser = RememberingParser(_optional("parsing").load_parser())
            return self._parser

    # The scenario is built on first use (not at import): its tables take a moment.
    def judge(self):
        """The shipped scenario: its world, full tree and hand-made mapping judge every agent."""
        with self._lock:
            return self.judge_unlocked()

    def judge_unlocked(self):
        """:meth:`judge`, for a caller that holds the lock."""
        if self._judge is None:
            from agents.product import world_triggers
            from agents.scenario import Scenario

            scenario = Scenario()
            self._judge = (scenario, world_triggers(scenario.world))
        return self._judge[0]

    def world_needs(self):
        """The matcher's knowledge of the shipped world (what each action needs and gives),
        built once."""
        with self._lock:
            if self._needs is None:
                from agents.story_learning.world_needs import WorldNeeds

                self._needs = WorldNeeds(self.judge_unlocked().world)
            return self._needs

    def world_triggers(self):
        """:func:`agents.product.world_triggers` of the shipped world, computed once."""
        self.judge()
        return self._judge[1]

    def learn(self, state: Mapping[str, Any]) -> Learned:
        """Everything derived from ``state`` (which must have stories)."""
        stories = state.get("stories")
        if not stories:
            raise StoryError("the project has no stories yet; upload or paste them", None)
        thresholds = _thresholds(state)
        k_read = _digest(stories["text"], stories["format"], stories["source"])
        corpus, known = self.cache.get("read", k_read, lambda: read_written(
            stories["text"], stories["format"], stories["source"]))
        min_size = int(thresholds["min_event_size"])
        k_cluster = _digest(k_read, min_size)
        base = self.cache.get("cluster", k_cluster, lambda: self._cluster(corpus, known,
                                                                          min_size, known is None and self.parser()))
        edits = list(state.get("edits") or ())
        k_edit = _digest(k_cluster, edits)
        clustering, errors = self.cache.get("edit", k_edit, lambda: _edited(base, edits))
        names = [e.name for e in clustering.events]
        k_order = _digest(k_edit, thresholds.get("precedence_confidence"),
                          thresholds.get("exclusion_threshold"))
        sequences, svg, toml, note = self.cache.get(
            "order", k_order, lambda: _ordered(clustering, thresholds))
        k_propose = _digest(k_edit)
        proposals = self.cache.get("propose", k_propose, lambda: _proposals(
            clustering, self.parser() if known is None else None, self.world_needs))
        chosen = dict(state.get("mapping") or {})
        choices, chosen_by = {}, {}
        for name in names:
            if name in chosen:
                choices[name], chosen_by[name] = list(chosen[name]), "researcher"
            else:
                choices[name] = [p["label"] for p in proposals.get(name, ()) if p["chosen"]]
                chosen_by[name] = "matcher"
        return Learned(corpus, clustering, errors, thresholds, sequences, svg, toml, note,
                       proposals, choices, chosen_by,
                       {"read": k_read, "cluster": k_cluster, "edit": k_edit,
                        "order": k_order, "propose": k_propose})

    def behaviour(self, learned: Learned):
        """What the agent will do under C1-C3 (cached on the clean corpus and the mapping)."""
        from study_server.workbench.behaviour import agent_behaviour

        key = _digest(learned.keys["order"], learned.choices)

        def make():
            judge = self.judge()
            tree = learned.full_tree
            for event in learned.removed_events:
                tree = tree.without_event(event)
            return agent_behaviour(judge.world, judge.world_map, tree,
                                   choice_mapping(learned.choices), judge.tree, judge.mapping,
                                   triggers=self.world_triggers())

        return self.cache.get("behaviour", key, make)

    def _cluster(self, corpus: WrittenCorpus, known: Mapping[str, str] | None,
                 min_size: int, parser=None) -> EventClustering:
        if known is not None:
            return _known_clustering(corpus, known, min_size)
        clustering = _optional("clustering")
        if clustering is None:
            raise StoryError("clustering free text needs agents.story_learning.clustering, "
                             "which is not installed here", None)
        import dataclasses

        config = dataclasses.replace(clustering.ClusteringConfig(), min_event_size=min_size)
        space = self.cache.get("space", _digest(corpus.source, [
            (s.id, s.text) for s in corpus.sentences()]), lambda: clustering.sentence_space(
                corpus, config, parser or None))
        if isinstance(parser, RememberingParser):
            parser.remember([s.text for s in space.sentences],
                            [s.story for s in space.sentences], space.features)
        return clustering.cluster_events(corpus, config, parser=parser or None, space=space)


def _edited(base: EventClustering, edits: list[dict]) -> tuple[EventClustering,
                                                                tuple[tuple[int, str], ...]]:
    clustering, errors = base, []
    for i, edit in enumerate(edits):
        try:
            clustering = apply_event_edit(clustering, edit)
        except EditError as error:
            errors.append((i, str(error)))
    return clustering, tuple(errors)


def _ordered(clustering: EventClustering, thresholds: Mapping[str, Any]):
    """(clean sequences, SVG, plot-graph TOML, note) of the events."""
    ordering = _optional("ordering")
    sequences = tuple(s for s in story_sequences(clustering) if s)
    if ordering is None or not hasattr(ordering, "learn_plot_graph"):
        return (sequences, None, None, "the plot-graph stage (agents.story_learning.ordering."
                "learn_plot_graph) is not installed: every story counts as clean and no plot "
                "graph is drawn")
    import dataclasses

    config = dataclasses.replace(
        ordering.OrderingConfig(), precedence_confidence=thresholds["precedence_confidence"],
        exclusion_threshold=thresholds["exclusion_threshold"])
    graph = ordering.learn_plot_graph(clustering, config)
    clean = tuple(tuple(s) for s in _clean_of(graph) if s)
    drawing = _optional("drawing")
    svg = None
    if drawing is not None:
        svg = drawing.draw_plot_graph(graph, fmt="svg").decode("utf-8")
    return clean, svg, graph.to_toml(), ""


def story_sequences(clustering: EventClustering) -> list[tuple[str, ...]]:
    """Each story's events in story order; a repeat counts unless it follows itself (two
    sentences telling one event), so a story examined twice keeps both examinations."""
    event_of = clustering.event_of()
    out = []
    for story in clustering.corpus.stories:
        events: list[str] = []
        for sentence in story.sentences:
            event = event_of.get(sentence.id)
            if event is not None and (not events or events[-1] != event):
                events.append(event)
        out.append(tuple(events))
    return out


def _clean_of(graph) -> list:
    """The clean corpus a learned plot graph allows, as event sequences."""
    for name in ("clean_sequences", "clean_corpus", "stories"):
        value = getattr(graph, name, None)
        if value is not None:
            value = value() if callable(value) else value
            if isinstance(value, Mapping):
                value = list(value.values())
            return [tuple(getattr(s, "names", s)) for s in value]
    raise TypeError(f"{type(graph).__name__} has no clean corpus attribute")


def _proposals(clustering: EventClustering, parser=None,
               world_needs=None) -> dict[str, list[dict[str, Any]]]:
    """Event -> candidate actions (label, cosine, confidence, chosen): an event named as a
    hand-made event is proposed its hand-made actions; the others, the matcher's (its three
    nearest labels and whatever it matched), or nothing without the matcher."""
    handmade = handmade_labels()
    out = {event.name: [{"label": label, "cosine": 1.0, "confidence": 1.0, "chosen": True,
                         "by": "name"} for label in handmade.get(event.name, ())]
           for event in clustering.events}
    matching = _optional("action_matching")
    if matching is not None and any(e.name not in handmade for e in clustering.events):
        matched = _matcher_proposals(matching, clustering, parser,
                                     world_needs() if world_needs else None)
        out.update({e: p for e, p in matched.items() if e not in handmade})
    return out


def _matcher_proposals(matching, clustering: EventClustering, parser,
                       world_needs=None) -> dict[str, list[dict]]:
    from study_server.workbench.mapping_choice import trigger_label

    texts = matching.event_texts(clustering.events, parser) if parser is not None else None
    proposed = matching.propose_mapping(clustering.events, texts=texts,
                                        world_needs=world_needs)
    out: dict[str, list[dict]] = {}
    for proposal in proposed.proposals:
        matched = {c.trigger for c in proposal.matched}
        shown, seen = [], set()
        for c in (*proposal.matched, *proposal.candidates[:3]):
            label = trigger_label(c.trigger)
            if label in seen:
                continue
            seen.add(label)
            shown.append({"label": label, "cosine": round(c.cosine, 4),
                          "confidence": round(c.confidence, 4),
                          "chosen": c.trigger in matched, "by": f"matcher ({c.label})"})
        out[proposal.event] = shown
    return out
