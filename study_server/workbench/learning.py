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

import dataclasses
import hashlib
import json
import threading
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from agents.story_learning.clustering_config import ClusteringConfig
from agents.story_learning.clustering_names import DEFAULT_CLUSTERING, named_clustering
from agents.story_learning.events import DiscardedSentence, EventClustering, LearnedEvent
from agents.story_learning.ordering_config import OrderingConfig
from agents.story_learning.parsing import RememberingParser
from agents.story_learning.written import Sentence, WrittenCorpus, WrittenStory
from agents.tree import TrajectoryTree
from study_server.workbench.event_edits import EditError, apply_event_edit
from study_server.workbench.mapping_choice import (
    choice_mapping,
    handmade_labels,
    stealing_labels,
    trigger_label,
)
from study_server.workbench.resources import (
    WorkbenchResources,
    pipeline_module,
    pipeline_modules,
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


def _digest(*parts: Any) -> str:
    text = json.dumps(parts, sort_keys=True, default=str, ensure_ascii=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:24]


class StageCache:
    """Stage results, each stage its own bounded least-recently-used cache (so that many
    cheap results, the solver's, never push out the few costly ones, a corpus's parses),
    safe across threads: a result being made by one thread is waited for, not made twice."""

    def __init__(self, size: int = 64) -> None:
        self._size = size
        self._stages: dict[str, OrderedDict[str, Any]] = {}
        self._making: dict[tuple[str, str], threading.Lock] = {}
        self._lock = threading.Lock()
        self.misses: list[str] = []
        """The stages computed (not found), most recent last: shows what an edit re-learnt."""
        self.observer: Callable[[str], None] | None = None
        """Told the name of each stage as this thread begins to make it (the pages' progress:
        :mod:`study_server.workbench.progress`)."""

    def get(self, stage: str, key: str, make: Callable[[], Any]) -> Any:
        """The result of ``stage`` for ``key``, made once."""
        while True:
            with self._lock:
                items = self._stages.setdefault(stage, OrderedDict())
                if key in items:
                    items.move_to_end(key)
                    return items[key]
                making = self._making.get((stage, key))
                if making is None:
                    making = self._making[(stage, key)] = threading.Lock()
                    making.acquire()
                    break
            with making:  # another thread makes it: wait, then look again
                pass
        try:
            if self.observer is not None:
                self.observer(stage)
            value = make()
            with self._lock:
                self.misses.append(stage)
                del self.misses[:-200]
                items[key] = value
                while len(items) > self._size:
                    items.popitem(last=False)
            return value
        finally:
            with self._lock:
                del self._making[(stage, key)]
            making.release()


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
    reading = pipeline_module("reading")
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
    graph: Any
    """The learned plot graph (None without the ordering stage); drawn by
    :meth:`Workbench.graph_svg`."""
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
    weights: dict[str, dict[str, tuple[float, float]]] = field(default_factory=dict)
    """Event -> label -> (weight, similarity) of the matcher's choices: its confidence and
    cosine, as in the mapping ``quixote stories learn`` writes (a researcher's choice weighs
    1)."""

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
    clustering, ordering = pipeline_module("clustering"), pipeline_module("ordering")
    out: dict[str, Any] = {"min_event_size": DEFAULT_MIN_EVENT_SIZE}
    if clustering is not None:
        out["min_event_size"] = ClusteringConfig().min_event_size
        out["clustering"] = DEFAULT_CLUSTERING
    if ordering is not None:
        defaults = OrderingConfig()
        out["precedence_confidence"] = defaults.precedence_confidence
        out["exclusion_threshold"] = defaults.exclusion_threshold
    out.update(given)
    return out


class Workbench:
    """The derivation of project states, with the stages' cache and the shared resources
    (parser, vectors, the judging scenario: :class:`WorkbenchResources`)."""

    def __init__(self, cache_size: int = 64,
                 resources: WorkbenchResources | None = None) -> None:
        self.cache = StageCache(cache_size)
        self.resources = resources or WorkbenchResources()
        self._parser: RememberingParser | None = None
        self._parser_lock = threading.Lock()

    def parser(self) -> RememberingParser:
        """The sentence parser of the clustering stage (spaCy when installed), remembering
        every sentence it parsed for this derivation."""
        with self._parser_lock:
            if self._parser is None:
                self._parser = RememberingParser(self.resources.parser())
            return self._parser

    def judge(self):
        """The shipped scenario: its world, full tree and hand-made mapping judge every agent."""
        return self.resources.judge()

    def world_needs(self):
        """The matcher's knowledge of the shipped world, built once."""
        return self.resources.world_needs()

    def world_triggers(self):
        """:func:`agents.product.world_triggers` of the shipped world, computed once."""
        return self.resources.world_triggers()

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
        named = thresholds.get("clustering", DEFAULT_CLUSTERING)
        k_cluster = _digest(k_read, min_size, None if known is not None else named)
        base = self.cache.get("cluster", k_cluster, lambda: self._cluster(
            corpus, known, min_size, self.parser() if known is None else None, named))
        edits = list(state.get("edits") or ())
        k_edit = _digest(k_cluster, edits)
        clustering, errors = self.cache.get("edit", k_edit, lambda: _edited(base, edits))
        names = [e.name for e in clustering.events]
        k_order = _digest(k_edit, thresholds.get("precedence_confidence"),
                          thresholds.get("exclusion_threshold"))
        sequences, graph, toml, note = self.cache.get(
            "order", k_order, lambda: _ordered(clustering, thresholds))
        k_propose = _digest(k_edit)
        proposals = self.cache.get("propose", k_propose, lambda: _proposals(
            clustering, self.resources, self.parser() if known is None else None))
        chosen = dict(state.get("mapping") or {})
        choices, chosen_by, weights = {}, {}, {}
        for name in names:
            if name in chosen:
                choices[name], chosen_by[name] = list(chosen[name]), "researcher"
            else:
                picked = [p for p in proposals.get(name, ()) if p["chosen"]]
                choices[name] = [p["label"] for p in picked]
                chosen_by[name] = "matcher"
                weights[name] = {p["label"]: (p.get("weight", 1.0), p.get("similarity", 1.0))
                                 for p in picked}
        return Learned(corpus, clustering, errors, thresholds, sequences, graph, toml, note,
                       proposals, choices, chosen_by,
                       {"read": k_read, "cluster": k_cluster, "edit": k_edit,
                        "order": k_order, "propose": k_propose}, weights)

    def behaviour(self, learned: Learned):
        """What the agent will do under C1-C3, cached on exactly what it is made of: the
        clean corpus, the events removed from its tree and the mapping of the events it
        tells, up to the events' names (:func:`_behaviour_key`). An edit that changes none
        of them, a rename or discarding an event no clean story tells, solves nothing."""
        # The solver and the policies are loaded at the first verdict (or the warm-up), not
        # when the server starts.
        from study_server.workbench.behaviour import agent_behaviour

        told = set(learned.full_tree.importance)
        choices = {e: labels for e, labels in learned.choices.items() if e in told}
        weights = {e: w for e, w in learned.weights.items() if e in told}
        key = _behaviour_key(learned.clean_sequences, learned.removed_events, choices, weights)

        def make():
            judge = self.judge()
            tree = learned.full_tree
            for event in learned.removed_events:
                tree = tree.without_event(event)
            return agent_behaviour(judge.world, judge.world_map, tree,
                                   choice_mapping(choices, weights),
                                   judge.tree, judge.mapping, triggers=self.world_triggers())

        return self.cache.get("behaviour", key, make)

    def graph_svg(self, learned: Learned) -> str | None:
        """The plot graph's picture, drawn when first asked for (the verdicts do not wait
        for it); None without the ordering or drawing stage."""
        drawing = pipeline_module("drawing")
        if learned.graph is None or drawing is None:
            return None
        return self.cache.get("draw", learned.keys["order"], lambda: drawing.draw_plot_graph(
            learned.graph, fmt="svg").decode("utf-8"))

    def _clustering_vectors(self, config):
        """The process's GloVe table when the clustering weighs word vectors (else None:
        without GloVe the clustering warns and goes on without, as it does alone)."""
        if config.vectors_weight <= 0 or config.vectors != "glove":
            return None
        try:
            vectors = self.resources.vectors()
            vectors.vector("the")
        except ValueError:
            return None
        return vectors

    def _cluster(self, corpus: WrittenCorpus, known: Mapping[str, str] | None,
                 min_size: int, parser=None,
                 named: str = DEFAULT_CLUSTERING) -> EventClustering:
        """The events: those ``known`` (a clean corpus), else the clustering ``named``
        (:mod:`agents.story_learning.clustering_names`) of the sentences."""
        if known is not None:
            return _known_clustering(corpus, known, min_size)
        clustering = pipeline_module("clustering")
        if clustering is None:
            raise StoryError("clustering free text needs agents.story_learning.clustering, "
                             "which is not installed here", None)
        config = named_clustering(named, dataclasses.replace(ClusteringConfig(),
                                                             min_event_size=min_size))
        # The whole corpus is parsed afresh (a parse depends on the other sentences: who
        # the characters are), then remembered for the matcher's event texts.
        space = self.cache.get("space", _digest(corpus.source, [
            (s.id, s.text) for s in corpus.sentences()]), lambda: clustering.sentence_space(
                corpus, config, parser.parser if isinstance(parser, RememberingParser)
                else parser or None, self._clustering_vectors(config)))
        if isinstance(parser, RememberingParser):
            parser.remember([s.text for s in space.sentences],
                            [s.story for s in space.sentences], space.features)
        return clustering.cluster_events(corpus, config, parser=parser or None, space=space)


def _behaviour_key(sequences: tuple[tuple[str, ...], ...], removed: list[str],
                   choices: Mapping[str, list[str]],
                   weights: Mapping[str, Mapping[str, tuple[float, float]]]) -> str:
    """The solver's input with each event named by its first place in the clean corpus.

    The tree is numbered in story order, the mapping is looked up by event, the removals are
    made in the order given, and the verdicts are judged against the shipped corpus in its
    own events: no number depends on what an event is called, so two states with one key
    have one answer.
    """
    number: dict[str, int] = {}
    for story in sequences:
        for event in story:
            number.setdefault(event, len(number))
    return _digest([[number[e] for e in story] for story in sequences],
                   [number[e] for e in removed],
                   sorted((number[e], labels) for e, labels in choices.items()),
                   sorted((number[e], sorted(w.items())) for e, w in weights.items()))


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
    """(clean sequences, plot graph, its TOML, note) of the events."""
    ordering = pipeline_module("ordering")
    sequences = tuple(s for s in story_sequences(clustering) if s)
    if ordering is None or not hasattr(ordering, "learn_plot_graph"):
        return (sequences, None, None, "the plot-graph stage (agents.story_learning.ordering."
                "learn_plot_graph) is not installed: every story counts as clean and no plot "
                "graph is drawn")
    config = dataclasses.replace(
        OrderingConfig(), precedence_confidence=thresholds["precedence_confidence"],
        exclusion_threshold=thresholds["exclusion_threshold"])
    graph = ordering.learn_plot_graph(clustering, config)
    clean = tuple(tuple(s) for s in _clean_of(graph) if s)
    return clean, graph, graph.to_toml(), ""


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


def _proposals(clustering: EventClustering, resources: WorkbenchResources,
               parser: RememberingParser | None) -> dict[str, list[dict[str, Any]]]:
    """Event -> candidate actions (label, cosine, confidence, chosen): an event named as a
    hand-made event is proposed its hand-made actions; the others, the matcher's (its three
    nearest labels and whatever it matched), or nothing without the matcher. With
    ``parser`` (free text), what each event's sentences say is matched (the matcher's
    ``event_texts``), else the event's name alone."""
    handmade = handmade_labels()
    out = {event.name: [{"label": label, "cosine": 1.0, "confidence": 1.0, "chosen": True,
                         "by": "name"} for label in handmade.get(event.name, ())]
           for event in clustering.events}
    matching = pipeline_module("action_matching")
    if matching is not None and any(e.name not in handmade for e in clustering.events):
        matched = _matcher_proposals(matching, clustering, resources, parser)
        out.update({e: p for e, p in matched.items() if e not in handmade})
    return out


def _matcher_proposals(matching, clustering: EventClustering, resources: WorkbenchResources,
                       parser: RememberingParser | None) -> dict[str, list[dict]]:
    # The process's one parser and one table of vectors: loading either is most of the
    # matcher's time, and the matcher loads them afresh when not given them.
    texts = matching.event_texts(clustering.events, parser) if parser is not None else None
    proposed = matching.propose_mapping(clustering.events, texts=texts,
                                        parser=resources.parser(),
                                        vectors=resources.vectors(),
                                        world_needs=resources.world_needs())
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
                          "chosen": c.trigger in matched, "by": f"matcher ({c.label})",
                          "weight": c.confidence, "similarity": c.cosine})
        out[proposal.event] = shown
    return out
