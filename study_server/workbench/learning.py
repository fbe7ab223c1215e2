"""From a project's state to everything derived from it, stage by stage, each stage cached
on exactly its inputs, so that an edit re-learns only what depends on it.

Stages: reading the stories (a corpus) -> events (the clustering, or the events a clean
corpus already names) -> the researcher's event edits -> the plot graph and the clean
corpus it allows -> the trajectory tree; the events -> the matcher's proposals -> the
mapping chosen; tree and mapping -> what the agent will do (:mod:`.behaviour`).

The stages are those of ``quixote stories learn`` (:mod:`agents.story_learning.pipeline`),
called here one by one: with the sentence encoder (the ``embed`` extra) the events are
grounded in the sentences of the project's world file, refined by their votes, the stories
the world cannot act out are dropped and the joined endings added; without it, Pharmacy
World's events are matched by the word-vector matcher (with GloVe, else the lexical
fallback), as that command does then, and the page says what is missing. Where a stage's
module is not installed, a stated fallback runs: a clean corpus (events known) needs no
reading or clustering; without the ordering stage every story counts as clean and no graph
is drawn; a clean corpus of Pharmacy World's hand-made events is proposed the hand-made
mapping's actions by their names.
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
from typing import TYPE_CHECKING, Any

from agents.mapping import EventMapping, Trigger
from agents.story_learning.action_matching import ProposedMapping
from agents.story_learning.clustering_config import ClusteringConfig, classic
from agents.story_learning.clustering_names import DEFAULT_CLUSTERING, named_clustering
from agents.story_learning.events import DiscardedSentence, EventClustering, LearnedEvent
from agents.story_learning.grounding import ground_events, grounded_mapping
from agents.story_learning.ordering_config import GROUNDED_ORDERING, OrderingConfig
from agents.story_learning.parsing import RememberingParser
from agents.story_learning.written import Sentence, WrittenCorpus, WrittenStory
from agents.tree import TrajectoryTree
from study_server.workbench.event_edits import EditError, apply_event_edit
from study_server.workbench.mapping_choice import (
    choice_mapping,
    handmade_labels,
    stealing_labels,
)
from study_server.workbench.resources import (
    WorkbenchResources,
    pipeline_module,
    pipeline_modules,
)
from study_server.workbench.worlds import ProjectWorld, project_world_name

if TYPE_CHECKING:
    from agents.story_learning.learned_stories import LearnedStories

__all__ = [
    "DEFAULT_MIN_EVENT_SIZE",
    "Learned",
    "StageCache",
    "StoryError",
    "Workbench",
    "choice_triggers",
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
    """The clean corpus: each story the plot graph allows (and, grounded, each joined one
    the world can act out), as its events."""
    graph: Any
    """The learned plot graph (None without the ordering stage), as the grounded pipeline
    leaves it: the stories the world cannot act out dropped, the joined ones added
    (:func:`agents.story_learning.pipeline.acted_out_graph`); drawn by
    :meth:`Workbench.graph_svg`."""
    graph_toml: str | None
    graph_note: str
    proposals: dict[str, list[dict[str, Any]]]
    """Event -> the matcher's candidates ``{label, cosine, confidence, chosen}`` (grounded:
    the share of its sentences voting for each)."""
    choices: dict[str, list[str]]
    """Event -> the labels in effect (the researcher's choice, else the proposal)."""
    chosen_by: dict[str, str]
    """Event -> ``researcher`` or ``matcher``."""
    keys: dict[str, str] = field(default_factory=dict)
    """Stage -> cache key (what the result depends on)."""
    mapping: EventMapping | None = None
    """The mapping in effect: the matcher's triggers, as ``quixote stories learn`` writes
    them in ``mapping.toml``, for the events the researcher left to it; the researcher's
    choices (each weighing 1) for the others."""
    world: ProjectWorld | None = None
    proposed: ProposedMapping | None = None
    """The matcher's whole proposal (None for a clean corpus's hand-made events matched by
    name alone)."""
    margins: dict[str, tuple[float, str]] = field(default_factory=dict)
    """Event -> (its winner's share of the votes less the runner-up's, the runner-up), when
    the events are grounded in the world's sentences."""
    notices: tuple[str, ...] = ()
    """What is missing here and what runs instead (the sentence encoder, GloVe), as
    ``quixote stories learn`` says it."""

    @cached_property
    def full_tree(self) -> TrajectoryTree:
        """The tree of the clean corpus, before removing unmapped events."""
        return TrajectoryTree.from_stories(self.clean_sequences)

    @property
    def removed_events(self) -> list[str]:
        """Events of the tree that map to no action: removed from it (paper 6.1)."""
        return sorted(e for e in self.full_tree.importance if not self.choices.get(e))

    @cached_property
    def tree(self) -> TrajectoryTree:
        """The tree the agent is trained on: the clean corpus's, without the removed events."""
        tree = self.full_tree
        for event in self.removed_events:
            tree = tree.without_event(event)
        return tree

    @cached_property
    def stories(self) -> LearnedStories | None:
        """What ``quixote stories learn`` reports of these events, graph and mapping (its
        :attr:`~agents.story_learning.learned_stories.LearnedStories.warnings` and
        ``events.json``), without its exact agent: the verdicts head every page. None without
        the ordering stage or the matcher's proposal."""
        if self.graph is None or self.proposed is None or self.mapping is None:
            return None
        # the report's stages (and the solver they import) load at the first derivation,
        # not when the server starts
        from agents.story_learning.agent_check import unpaid_preconditions
        from agents.story_learning.learned_stories import LearnedStories

        told = sum(len(s) for s in self.clean_sequences)
        mapped = sum(1 for s in self.clean_sequences for e in s if e in self.mapping.triggers)
        needs = self.world.needs
        return LearnedStories(self.clustering, self.graph,
                              dataclasses.replace(self.proposed, mapping=self.mapping),
                              self.tree, self.full_tree.n_nodes, mapped / max(told, 1),
                              unpaid_preconditions(self.mapping, self.tree, needs), (),
                              None, needs.needed_items())

    @property
    def warnings(self) -> list[str]:
        """What a researcher must know before training: what is missing here, then what
        ``quixote stories learn`` warns of (what no story tells first)."""
        learned = self.stories
        return [*self.notices, *(learned.warnings if learned is not None else ())]

    def stealing_warnings(self) -> dict[str, str]:
        """Removed events whose removal is known to invite stealing, with the warning
        (Pharmacy World's, from the paper's experiment)."""
        if self.world is not None and not self.world.is_pharmacy:
            return {}
        risky = stealing_labels()
        out = {}
        for event in self.removed_events:
            best = self.proposals.get(event, ())[:1]
            known = {p["label"] for p in best} & risky
            if known:
                out[event] = (f"maps to no action, but it is the story's {sorted(known)[0]!r}:"
                              " without it in the tree the paper's agent steals")
        return out


def _thresholds(state: Mapping[str, Any], grounded: bool) -> dict[str, Any]:
    given = dict(state.get("thresholds") or {})
    clustering, ordering = pipeline_module("clustering"), pipeline_module("ordering")
    out: dict[str, Any] = {"min_event_size": DEFAULT_MIN_EVENT_SIZE}
    if clustering is not None:
        out["min_event_size"] = (ClusteringConfig() if grounded
                                 else classic()).min_event_size
        out["clustering"] = DEFAULT_CLUSTERING
    if ordering is not None:
        defaults = GROUNDED_ORDERING if grounded else OrderingConfig()
        out["precedence_confidence"] = defaults.precedence_confidence
        out["exclusion_threshold"] = defaults.exclusion_threshold
    out.update(given)
    return out


class Workbench:
    """The derivation of project states, with the stages' cache and the shared resources
    (parser, encoder, vectors, each project's world: :class:`WorkbenchResources`)."""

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

    def world(self, state: Mapping[str, Any]) -> ProjectWorld:
        """The world the project of ``state`` named, made once a process."""
        return self.resources.world(project_world_name(state))

    def judge(self):
        """The shipped scenario: its world, full tree and hand-made mapping judge every
        Pharmacy World agent."""
        return self.resources.judge()

    def world_needs(self):
        """The matcher's knowledge of the shipped world, built once."""
        return self.resources.world_needs()

    def world_triggers(self):
        """:func:`agents.product.world_triggers` of the shipped world, computed once."""
        return self.resources.world_triggers()

    def learn(self, state: Mapping[str, Any]) -> Learned:
        """Everything derived from ``state`` (which must have stories), by the stages of
        ``quixote stories learn`` (:mod:`agents.story_learning.pipeline`): with the sentence
        encoder, events grounded in the world's sentences and refined by their votes, the
        stories the world cannot act out dropped and the joined endings added; without it
        (Pharmacy World only), the word-vector matcher, as that command runs then."""
        stories = state.get("stories")
        if not stories:
            raise StoryError("the project has no stories yet; upload or paste them", None)
        world = self.world(state)
        encoder = self.resources.encoder()
        grounded = encoder is not None
        if not grounded and not world.is_pharmacy:
            raise StoryError(f"{world.title}'s events are grounded in its sentences, with the "
                             "sentence encoder (the embed extra), which is not installed "
                             "here; only Pharmacy World has a matcher without it", None)
        notices = tuple(self.resources.notices(grounded))
        thresholds = _thresholds(state, grounded)
        k_read = _digest(stories["text"], stories["format"], stories["source"])
        corpus, known = self.cache.get("read", k_read, lambda: read_written(
            stories["text"], stories["format"], stories["source"]))
        by_name = known is not None and world.is_pharmacy  # the hand-made events' names
        min_size = int(thresholds["min_event_size"])
        named = thresholds.get("clustering", DEFAULT_CLUSTERING)
        k_cluster = _digest(k_read, min_size, None if known is not None else named,
                            world.name if grounded and not by_name else None, grounded)
        base, votes = self.cache.get("cluster", k_cluster, lambda: self._cluster(
            corpus, known, min_size, self.parser() if known is None else None, named,
            world if grounded and not by_name else None))
        edits = list(state.get("edits") or ())
        k_edit = _digest(k_cluster, edits)
        clustering, errors = self.cache.get("edit", k_edit, lambda: _edited(base, edits))
        names = [e.name for e in clustering.events]
        k_order = _digest(k_edit, thresholds.get("precedence_confidence"),
                          thresholds.get("exclusion_threshold"), grounded)
        graph, toml, note = self.cache.get(
            "order", k_order, lambda: _ordered(clustering, thresholds, grounded))
        k_propose = _digest(k_edit)
        proposed, proposals, margins = self.cache.get("propose", k_propose, lambda: _proposals(
            clustering, self.resources, world, self.parser() if known is None else None,
            votes, by_name))
        chosen = dict(state.get("mapping") or {})
        choices, chosen_by, triggers = {}, {}, {}
        matched = proposed.mapping.triggers if proposed is not None else {}
        for name in names:
            if name in chosen:
                choices[name], chosen_by[name] = list(chosen[name]), "researcher"
                found = choice_triggers(chosen[name], world)
            else:
                choices[name] = [p["label"] for p in proposals.get(name, ()) if p["chosen"]]
                chosen_by[name] = "matcher"
                found = (matched[name] if name in matched
                         else choice_triggers(choices[name], world))
            if found:
                triggers[name] = found
        mapping = world.mapping(triggers, tuple(n for n in names if n not in triggers))
        acted = grounded and not by_name  # the grounded pipeline: the mapping decides
        k_act = _digest(k_order, _mapping_key(mapping) if acted else None, world.name)
        graph, sequences = self.cache.get("act", k_act, lambda: _acted_out(
            clustering, graph, mapping, world, acted))
        return Learned(corpus, clustering, errors, thresholds, sequences, graph, toml, note,
                       proposals, choices, chosen_by,
                       {"read": k_read, "cluster": k_cluster, "edit": k_edit,
                        "order": k_order, "propose": k_propose, "act": k_act},
                       mapping, world, proposed, margins, notices)

    def behaviour(self, learned: Learned):
        """What the agent will do under C1-C3, cached on exactly what it is made of: the
        world, the clean corpus, the events removed from its tree and the mapping of the
        events it tells, up to the events' names (:func:`_behaviour_key`). An edit that
        changes none of them, a rename or discarding an event no clean story tells, solves
        nothing."""
        # The solver and the policies are loaded at the first verdict (or the warm-up), not
        # when the server starts.
        from study_server.workbench.behaviour import agent_behaviour, checked_behaviour

        world = learned.world
        told = set(learned.full_tree.importance)
        triggers = {e: t for e, t in learned.mapping.triggers.items() if e in told}
        key = _behaviour_key(learned.clean_sequences, learned.removed_events, triggers,
                             world.name)
        mapping = world.mapping(triggers)

        def make():
            if world.judge is None:
                return checked_behaviour(world.tables, learned.tree, mapping,
                                         triggers=world.triggers)
            judge = world.judge
            return agent_behaviour(judge.world, judge.world_map, learned.tree, mapping,
                                   judge.tree, judge.mapping, triggers=world.triggers)

        return self.cache.get("behaviour", key, make)

    def graph_svg(self, learned: Learned) -> str | None:
        """The plot graph's picture, drawn when first asked for (the verdicts do not wait
        for it); None without the ordering or drawing stage."""
        drawing = pipeline_module("drawing")
        if learned.graph is None or drawing is None:
            return None
        return self.cache.get("draw", learned.keys["act"], lambda: drawing.draw_plot_graph(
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
                 min_size: int, parser=None, named: str = DEFAULT_CLUSTERING,
                 world: ProjectWorld | None = None):
        """The events and, with ``world``, every sentence's vote for its sentences: those
        ``known`` (a clean corpus, as named), else the clustering ``named``
        (:mod:`agents.story_learning.clustering_names`) of the sentences, refined by the
        votes as ``quixote stories learn`` refines them
        (:func:`agents.story_learning.pipeline.grounded_clustering`)."""
        # the pipeline's stages (and the solver they import) load at the first derivation,
        # not when the server starts
        from agents.story_learning.pipeline import grounded_clustering

        encoder = self.resources.encoder()
        if known is not None:
            events = _known_clustering(corpus, known, min_size)
        else:
            events = self._clustered(corpus, min_size, parser, named, encoder)
        if world is None:
            return events, None
        try:
            parsing = parser if parser is not None else self.resources.parser()
            # the docs the clustering's parse kept: each text parsed once, as the CLI does
            return grounded_clustering(events, encoder, world.words, world.needs,
                                       refine=known is None, nlp=getattr(parsing, "nlp", None),
                                       parsed=getattr(parsing, "docs", None))
        except ValueError as error:  # a world file without sentences
            raise StoryError(str(error), None) from None

    def _clustered(self, corpus: WrittenCorpus, min_size: int, parser, named: str,
                   encoder) -> EventClustering:
        clustering = pipeline_module("clustering")
        if clustering is None:
            raise StoryError("clustering free text needs agents.story_learning.clustering, "
                             "which is not installed here", None)
        # the shipped constants with the encoder, the classic ones without (as the CLI)
        config = named_clustering(named, dataclasses.replace(
            ClusteringConfig() if encoder is not None else classic(), min_event_size=min_size))
        # The whole corpus is parsed afresh (a parse depends on the other sentences: who
        # the characters are), then remembered for the matcher's event texts.
        space = self.cache.get("space", _digest(corpus.source, encoder is not None, [
            (s.id, s.text) for s in corpus.sentences()]), lambda: clustering.sentence_space(
                corpus, config, parser.parser if isinstance(parser, RememberingParser)
                else parser or None, self._clustering_vectors(config), encoder))
        if isinstance(parser, RememberingParser):
            parser.remember([s.text for s in space.sentences],
                            [s.story for s in space.sentences], space.features)
        try:
            return clustering.cluster_events(corpus, config, parser=parser or None,
                                             space=space)
        except ValueError as error:
            raise StoryError(str(error), None) from None


def choice_triggers(labels, world: ProjectWorld) -> tuple[Trigger, ...]:
    """The triggers of a researcher's labels (each weighing 1)."""
    return choice_mapping({"event": labels}, world=world).triggers.get("event", ())


def _mapping_key(mapping: EventMapping) -> list:
    return sorted((e, [(t.trigger, t.weight, t.similarity) for t in ts])
                  for e, ts in mapping.triggers.items())


def _acted_out(clustering: EventClustering, graph, mapping: EventMapping,
               world: ProjectWorld, grounded: bool):
    """(the graph, its clean corpus as event sequences): grounded, without the stories the
    world cannot act out and with the joined endings it can, as ``quixote stories learn``
    makes it; every story when there is no ordering stage."""
    # the pipeline's stages (and the solver they import) load at the first derivation, not
    # when the server starts
    from agents.story_learning.pipeline import acted_out_graph

    if graph is None:
        return None, tuple(s for s in story_sequences(clustering) if s)
    if grounded:
        graph = acted_out_graph(graph, mapping, world.tables)
    return graph, tuple(tuple(s) for s in _clean_of(graph) if s)


def _behaviour_key(sequences: tuple[tuple[str, ...], ...], removed: list[str],
                   triggers: Mapping[str, tuple[Trigger, ...]], world: str) -> str:
    """The solver's input with each event named by its first place in the clean corpus.

    The tree is numbered in story order, the mapping is looked up by event, the removals are
    made in the order given, and the verdicts are judged against the world's own corpus (or
    the learned tree itself): no number depends on what an event is called, so two states
    with one key have one answer.
    """
    number: dict[str, int] = {}
    for story in sequences:
        for event in story:
            number.setdefault(event, len(number))
    return _digest(world, [[number[e] for e in story] for story in sequences],
                   [number[e] for e in removed],
                   sorted((number[e], [(t.trigger, t.weight, t.similarity) for t in ts])
                          for e, ts in triggers.items()))


def _edited(base: EventClustering, edits: list[dict]) -> tuple[EventClustering,
                                                                tuple[tuple[int, str], ...]]:
    clustering, errors = base, []
    for i, edit in enumerate(edits):
        try:
            clustering = apply_event_edit(clustering, edit)
        except EditError as error:
            errors.append((i, str(error)))
    return clustering, tuple(errors)


def _ordered(clustering: EventClustering, thresholds: Mapping[str, Any], grounded: bool):
    """(plot graph, its TOML, note) of the events, ordered with the constants of
    ``quixote stories learn`` (:data:`~agents.story_learning.ordering_config.GROUNDED_ORDERING`
    when grounded) and the state's thresholds."""
    ordering = pipeline_module("ordering")
    if ordering is None or not hasattr(ordering, "learn_plot_graph"):
        return (None, None, "the plot-graph stage (agents.story_learning.ordering."
                "learn_plot_graph) is not installed: every story counts as clean and no plot "
                "graph is drawn")
    config = dataclasses.replace(
        GROUNDED_ORDERING if grounded else OrderingConfig(),
        precedence_confidence=thresholds["precedence_confidence"],
        exclusion_threshold=thresholds["exclusion_threshold"])
    graph = ordering.learn_plot_graph(clustering, config)
    if not graph.kept:
        raise StoryError(f"{clustering.corpus.source}: the learned plot graph allows none of "
                         f"the {len(graph.dropped)} stories", None)
    return graph, graph.to_toml(), ""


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
               world: ProjectWorld, parser: RememberingParser | None, votes,
               by_name: bool):
    """(the matcher's :class:`ProposedMapping` or None, event -> candidate actions
    ``{label, cosine, confidence, chosen}``, event -> (margin, runner-up)).

    ``by_name`` (a clean corpus in Pharmacy World): an event named as a hand-made event is
    proposed its hand-made actions, and nothing more is matched. Else, with ``votes`` (the
    sentence encoder), the events are grounded in the world's sentences
    (:func:`agents.story_learning.grounding.grounded_mapping`), each candidate the share of
    its sentences voting for it; without, the word-vector matcher (Pharmacy World), with
    the nearest three labels. With ``parser`` (free text), what each event's sentences say
    is matched (the matcher's ``event_texts``), else the event's name alone."""
    if by_name:
        handmade = handmade_labels()
        return None, {event.name: [{"label": label, "cosine": 1.0, "confidence": 1.0,
                                    "chosen": True, "by": "name"}
                                   for label in handmade.get(event.name, ())]
                      for event in clustering.events}, {}
    if votes is not None:
        proposed = grounded_mapping(clustering.events, resources.encoder(), world.words,
                                    votes)
        groundings, _ = ground_events(clustering.events, None, world.words, votes)
        margins = {g.event: (round(g.margin, 4), g.votes[1][0] if len(g.votes) > 1 else "")
                   for g in groundings}
        by = "grounded"
    else:
        matching = pipeline_module("action_matching")
        if matching is None:
            return None, {event.name: [] for event in clustering.events}, {}
        # The process's one parser and one table of vectors: loading either is most of the
        # matcher's time, and the matcher loads them afresh when not given them.
        texts = matching.event_texts(clustering.events, parser) if parser is not None else None
        proposed = matching.propose_mapping(clustering.events, texts=texts,
                                            parser=resources.parser(),
                                            vectors=resources.vectors(),
                                            world_needs=world.needs)
        margins, by = {}, "matcher"
    out: dict[str, list[dict]] = {}
    for proposal in proposed.proposals:
        matched = {c.trigger for c in proposal.matched}
        shown, seen = [], set()
        for c in (*proposal.matched, *proposal.candidates[:3]):
            label = world.label_of(c.trigger)
            if label in seen:
                continue
            seen.add(label)
            shown.append({"label": label, "cosine": round(c.cosine, 4),
                          "confidence": round(c.confidence, 4),
                          "chosen": c.trigger in matched, "by": f"{by} ({c.label})"})
        out[proposal.event] = shown
    return proposed, out, margins
