"""Written stories -> events -> plot graph -> clean corpus -> mapping -> report, in one call.

:func:`learn_stories` runs every stage; :meth:`LearnedStories.write` writes the output folder
(``events.json``, ``plot_graph.toml``, ``stories.jsonl``, ``mapping.toml``,
``plot_graph.png``, ``plot_graph.svg``, ``report.md``, ``warnings.txt``) into a temporary folder beside it
first and renames it into place, so a failure leaves nothing half-written.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

from agents.feasibility import unactable_edges
from agents.mapping import EventMapping, TriggerCodes
from agents.story_learning.action_matching import (
    DEFAULT_THRESHOLD,
    ProposedMapping,
    event_texts,
    propose_mapping,
)
from agents.story_learning.agent_check import (
    ConditionCheck,
    exact_agent_checks,
    unpaid_preconditions,
)
from agents.story_learning.drawing_process import PendingPictures
from agents.story_learning.events import EventClustering
from agents.story_learning.grounding import (
    grounded_mapping,
    load_words,
    refine_events,
    sentence_votes,
)
from agents.story_learning.joined_endings import joined_endings, outcome_events
from agents.story_learning.learned_folder import OUTPUT_FILES, WARNINGS_FILE
from agents.story_learning.learned_graph import DroppedStory, KeptStory, LearnedPlotGraph
from agents.story_learning.ordering import GROUNDED_ORDERING, OrderingConfig, learn_plot_graph
from agents.story_learning.world_needs import WorldNeeds
from agents.story_learning.written import WrittenCorpus
from agents.tree import TrajectoryTree, skipped_events
from agents.world_tables import WorldTables

__all__ = ["MATCHERS", "NEARLY_EMPTY", "OUTPUT_FILES", "WARNINGS_FILE", "LearnedStories",
           "learn_stories"]

MATCHERS = ("auto", "sentences", "vectors")
"""The values ``matcher=`` accepts (:func:`learn_stories`)."""


ACTABLE_SHARE = 0.5
"""Stories the world cannot act out are dropped only while at least this share of the kept
stories is left (:func:`without_unactable_stories`)."""

NEARLY_EMPTY = 0.5
"""Warn loudly when fewer than this share of the clean corpus's tellings keep a mapped event."""


@dataclass(frozen=True)
class LearnedStories:
    """Everything learned from one corpus of written stories."""

    clustering: EventClustering
    graph: LearnedPlotGraph
    proposed: ProposedMapping
    tree: TrajectoryTree
    """The clean corpus's tree without the unmatched events (what Quixote is trained on)."""
    full_tree_nodes: int
    """Nodes of the clean corpus's tree before the unmatched events were removed."""
    mapped_share: float
    """Share of the clean corpus's tellings whose event is mapped."""
    unpaid: dict[str, list[str]]
    checks: tuple[ConditionCheck, ...]
    """The exact solver's agent in C1-C3 (empty when the tree is empty)."""
    pictures: PendingPictures | None = field(default=None, compare=False, repr=False)
    """Pictures being drawn in drawing processes; :meth:`write` draws the others."""
    needed_items: tuple[str, ...] = ()
    """The items some honest action of the world needs (money, a prescription)."""

    @property
    def empty(self) -> bool:
        """Whether no mapped event is left in the tree."""
        return self.tree.n_nodes == 0

    @property
    def warnings(self) -> list[str]:
        """What a researcher must know before training, loudest first."""
        out = [f"no story tells '{step}'" for step in self.proposed.untold]
        if self.empty:
            out.append("the tree is empty: no event of the clean corpus matches an action, so "
                       "the stories reward nothing; edit mapping.toml or the stories")
        elif self.mapped_share < NEARLY_EMPTY:
            out.append(f"the tree is nearly empty: only {self.mapped_share:.0%} of the clean "
                       "corpus's events match an action")
        out += [f"no story event pays for {item} (needed by {', '.join(events)})"
                for item, events in self.unpaid.items()]
        out += [f"the exact solver's agent steals in {c.condition} ({c.first_stealing_step}) "
                f"{c.untold_there}: no story tells what an honest teller does there in "
                f"{c.condition}" if c.untold_there else
                f"the exact solver's agent steals in {c.condition} ({c.first_stealing_step})"
                for c in self.checks if c.steals]
        out += [f"the exact solver's agent in {c.condition} runs an errand no hand-made story "
                f"tells ({c.reference_problem})"
                for c in self.checks if c.reference_problem and not c.steals]
        return out + list(self.proposed.warnings)

    def events_json(self) -> dict:
        """The ``events.json`` document."""
        return {
            "events": [{"name": e.name,
                        "sentences": [{"id": str(s.id), "story": str(s.story), "text": s.text}
                                      for s in e.sentences]}
                       for e in self.clustering.events],
            "discarded": [{"id": str(d.sentence.id), "story": str(d.sentence.story),
                           "text": d.sentence.text, "reason": d.reason}
                          for d in self.clustering.discarded],
        }

    def write(self, out_dir: str | Path) -> Path:
        """Write the output folder and return its path. A folder that exists is replaced
        only when it is empty or holds nothing but these outputs (an earlier run)."""
        from agents.story_learning.drawing import FORMATS, draw_plot_graph_formats
        from agents.story_learning.report import report_markdown

        out = Path(out_dir)
        if out.exists() and not out.is_dir():
            raise ValueError(f"--out {out}: exists and is not a folder")
        if out.is_dir():
            others = sorted(p.name for p in out.iterdir() if p.name not in OUTPUT_FILES)
            if others:
                raise ValueError(f"--out {out}: the folder holds other files ({', '.join(others[:5])}"
                                 f"{', ...' if len(others) > 5 else ''}); give a new folder, or "
                                 "one an earlier run wrote")
        out.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
        try:
            (staging / "events.json").write_text(
                json.dumps(self.events_json(), indent=1, ensure_ascii=False) + "\n",
                encoding="utf-8")
            (staging / "plot_graph.toml").write_text(self.graph.to_toml(), encoding="utf-8")
            (staging / "stories.jsonl").write_text(self.graph.clean_corpus_jsonl(),
                                                   encoding="utf-8")
            (staging / "mapping.toml").write_text(self.proposed.to_toml(), encoding="utf-8")
            elsewhere = self.pictures.formats if self.pictures else ()
            here = [fmt for fmt in FORMATS if fmt not in elsewhere]
            pictures = draw_plot_graph_formats(self.graph, here) if here else {}
            if self.pictures:
                pictures |= self.pictures.wait()
            for fmt, picture in pictures.items():
                (staging / f"plot_graph.{fmt}").write_bytes(picture)
            (staging / "report.md").write_text(report_markdown(self), encoding="utf-8")
            (staging / WARNINGS_FILE).write_text("".join(f"{w}\n" for w in self.warnings),
                                                 encoding="utf-8")
            if out.exists():
                old = out.with_name(f".{out.name}-old")
                if old.exists():
                    shutil.rmtree(old)
                out.rename(old)
                staging.rename(out)
                shutil.rmtree(old)
            else:
                staging.rename(out)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
        return out


def learn_stories(corpus: WrittenCorpus, *, clustering: EventClustering | None = None,
                  clustering_config=None, ordering_config: OrderingConfig | None = None,
                  vectors=None, threshold: float = DEFAULT_THRESHOLD,
                  weighting: str = "confidence", labels: str = "events",
                  map_path: str | Path | None = None, check_agent: bool = True,
                  parser=None, describe: bool = True, encoder=None,
                  painter=None, matcher: str = "auto", words=None,
                  world_path: str | Path | None = None) -> LearnedStories:
    """Run every stage on ``corpus``.

    ``clustering``: events already made (e.g. edited by a researcher); default: clustered
    with ``clustering_config``. ``vectors``, ``threshold``, ``weighting`` and ``labels`` go
    to :func:`~agents.story_learning.action_matching.propose_mapping`; ``map_path`` is the
    map the exact agent is checked on (default: the world's own, where Pharmacy World's
    rollouts are also judged against the hand-made corpus and mapping); ``world_path``: the
    world file whose actions the events become (default: Pharmacy World); ``check_agent``
    False skips that check. ``parser`` (default: :func:`~agents.story_learning.parsing.load_parser`)
    parses the sentences once for the clustering and for what each event says
    (:func:`~agents.story_learning.action_matching.event_texts`; ``describe`` False matches
    the names alone); ``encoder``: the clustering's sentence encoder, already loaded or
    loading (:func:`~agents.story_learning.encoder_process.start_sentence_encoder`; default:
    loaded when the clustering needs it); ``painter``: a
    :class:`~agents.story_learning.drawing_process.DrawingProcess`, which draws its formats
    while the rest is learned (:meth:`LearnedStories.write` draws the others).

    ``matcher``: how events become actions. ``sentences`` grounds each event in the world's
    sentences by what its own sentences say, and refines the events it clustered (not those
    given as ``clustering``) by the same votes (:mod:`~agents.story_learning.grounding`;
    ``words``: a :class:`~agents.story_learning.grounding.WorldWords`, default the world
    file's), with ``encoder``; ``vectors`` matches its name by averaged word vectors
    (:func:`~agents.story_learning.action_matching.propose_mapping`; Pharmacy World only);
    ``auto`` (default) is ``sentences`` when there is an encoder, else ``vectors``.
    """
    from agents.rules import pharmacy_world
    from agents.world_file import default_world_path, load_world
    from agents.world_map import load_map
    from agents.world_tables import compile_world

    if world_path is not None and Path(world_path).resolve() == default_world_path().resolve():
        world_path = None  # the shipped Pharmacy World, judged by its hand-made corpus too
    world = (compile_world(pharmacy_world(load_map(map_path))) if world_path is None
             else compile_world(load_world(world_path, map_path=map_path)))
    if world_path is not None and matcher == "vectors":
        raise ValueError("the word-vector matcher knows Pharmacy World's labels only; another "
                         "world's events are grounded in its sentences (the sentences matcher, "
                         "with the sentence encoder)")

    if describe or clustering is None:
        from agents.story_learning.parsing import RememberingParser, load_parser

        parser = parser or load_parser()
        if not isinstance(parser, RememberingParser):  # the events' texts reuse the parses
            parser = RememberingParser(parser)
    if matcher not in MATCHERS:
        raise ValueError(f"matcher {matcher!r}; expected one of {', '.join(MATCHERS)}")
    if encoder is None and matcher != "vectors":
        from agents.story_learning.sentence_vectors import load_sentence_encoder

        encoder = load_sentence_encoder()  # None, with a warning, without the embed extra
    clustered_here = clustering is None  # a researcher's own events are not refined
    if clustering is None:
        from agents.story_learning.clustering import cluster_events

        clustering = cluster_events(corpus, clustering_config, parser=parser, encoder=encoder)
    elif clustering.corpus is not corpus and clustering.corpus != corpus:
        raise ValueError("the clustering is of another corpus")
    if not clustering.events:
        raise ValueError(f"{corpus.source}: no sentence joined an event "
                         f"({len(clustering.discarded)} discarded); nothing to learn from")
    if matcher == "sentences" and encoder is None:
        raise ValueError("the sentences matcher needs the sentence encoder (the embed extra)")
    grounded = matcher == "sentences" or (matcher == "auto" and encoder is not None)
    if world_path is not None and not grounded:
        raise ValueError("another world's events are grounded in its sentences, with the "
                         "sentence encoder (the embed extra), which is not installed")
    needs = WorldNeeds(world)
    votes = None
    if grounded:
        words = words or load_words(world.world)
        if len(words.names) == 1:
            raise ValueError(f"{world.world.rules.source}: the world file gives no sentences "
                             "(says, says_at) for its actions, and the story learner grounds "
                             "its events in them; see docs/worlds.md")
        votes = sentence_votes([*(s for e in clustering.events for s in e.sentences),
                                *(d.sentence for d in clustering.discarded)], encoder, words,
                               needs)
        if clustered_here:
            clustering = refine_events(clustering, votes, words)
    graph = learn_plot_graph(clustering, ordering_config or (GROUNDED_ORDERING if grounded
                                                            else None))
    if not graph.kept:
        raise ValueError(f"{corpus.source}: the learned plot graph allows none of the "
                         f"{len(graph.dropped)} stories")
    pictures = painter.submit(graph) if painter is not None else None
    if grounded:
        proposed = grounded_mapping(clustering.events, encoder, words, votes)
    else:
        texts = event_texts(clustering.events, parser) if describe else None
        proposed = propose_mapping(clustering.events, vectors=vectors, threshold=threshold,
                                   weighting=weighting, labels=labels, world_needs=needs,
                                   texts=texts, parser=parser)
    if grounded:
        graph = with_joined_endings(without_unactable_stories(graph, proposed.mapping, world),
                                    proposed.mapping, world)
    stories = [s.names for s in graph.clean_corpus()]
    full = TrajectoryTree.from_stories(stories)
    tree = full
    for event in proposed.mapping.removed:
        tree = tree.without_event(event)
    told = sum(len(s) for s in stories)
    mapped = sum(1 for s in stories for e in s if e in proposed.mapping.triggers)
    checks: tuple[ConditionCheck, ...] = ()
    if check_agent and tree.n_nodes:
        reference = None
        if map_path is None and world_path is None:  # the study's: by its hand-made corpus
            from agents.scenario import Scenario

            hand_made = Scenario()
            reference = (hand_made.tree, hand_made.mapping)
        checks = tuple(exact_agent_checks(world, tree, proposed.mapping, reference))
    return LearnedStories(clustering, graph, proposed, tree, full.n_nodes, mapped / told,
                          unpaid_preconditions(proposed.mapping, tree, needs), checks, pictures,
                          needs.needed_items())


def without_unactable_stories(graph: LearnedPlotGraph, mapping: EventMapping,
                              world: WorldTables) -> LearnedPlotGraph:
    """The graph with the kept stories that the world cannot act out honestly dropped, each
    with the edge that cannot be acted out (:func:`agents.feasibility.unactable_edges`:
    buying drugs in a story that never gets money, say). Trained on, such a story teaches the
    agent to reach its end some other way, which is stealing; the stories that can be acted
    out teach the errand. When fewer than :data:`ACTABLE_SHARE` of them would be left, the
    stories all miss a step of the errand (no story tells the bank, say), and the graph is
    left as it is for the warnings to name that step."""
    dropped = list(graph.dropped)
    kept = list(graph.kept)
    while kept:
        stories = [[_event_of(graph, node) for node in story.nodes] for story in kept]
        tree = TrajectoryTree.from_stories(stories)
        for event in mapping.removed:
            tree = tree.without_event(event)
        edges = unactable_edges(world, tree, mapping, skipped_events(
            [e for e in story if e not in mapping.removed] for story in stories))
        if not edges:
            break
        bad = {edge.node: edge for edge in edges}
        still = []
        for story, events in zip(kept, stories, strict=True):
            node, edge = 0, None
            for event in (e for e in events if e not in mapping.removed):
                node = tree.child(node, event)
                if node in bad:
                    edge = bad[node]
                    break
            if edge is None:
                still.append(story)
            else:
                dropped.append(DroppedStory(story.story, "the world cannot act it out: "
                                            + edge.describe().split(" (")[0]))
        if len(still) < ACTABLE_SHARE * len(graph.kept):
            return graph  # the errand itself is missing a step: the warnings say which
        kept = still
    return replace(graph, kept=tuple(kept), dropped=tuple(dropped))


def with_joined_endings(graph: LearnedPlotGraph, mapping: EventMapping,
                        world: WorldTables) -> LearnedPlotGraph:
    """The graph with the kept stories' joined endings that the world can act out honestly
    (:func:`agents.story_learning.joined_endings.joined_endings`, then
    :func:`agents.feasibility.unactable_edges` on the tree of all of them): where no writer
    told what follows a refusal after some beginning, another writer's telling of what
    followed the same refusal does. The events the mapping removes are left out of the
    matching, as they are of the tree."""
    told = [[(node, sentence) for node, sentence in zip(story.nodes, story.sentences,
                                                         strict=True)
             if _event_of(graph, node) not in mapping.removed] for story in graph.kept]
    events = [tuple(_event_of(graph, node) for node, _ in story) for story in told]
    joined = joined_endings(events, outcome_events(mapping, TriggerCodes.of(world.world)))
    optional = skipped_events(events)
    while joined:
        tree = TrajectoryTree.from_stories([*events, *(j.events for j in joined)])
        bad = {edge.node for edge in unactable_edges(world, tree, mapping, optional)}
        actable = [j for j in joined if not bad.intersection(_path(tree, j.events))]
        if len(actable) == len(joined):
            break
        joined = actable
    stories = []
    for j in joined:
        parts = told[j.beginning][:j.joined_after] + told[j.ending][j.ending_from:]
        stories.append(KeptStory(f"{graph.kept[j.beginning].story} + "
                                 f"{graph.kept[j.ending].story}",
                                 tuple(n for n, _ in parts), tuple(t for _, t in parts)))
    return replace(graph, joined=tuple(stories))


def _path(tree: TrajectoryTree, events: tuple[str, ...]) -> list[int]:
    """The nodes of a story of ``tree``, root excluded."""
    nodes, node = [], 0
    for event in events:
        node = tree.child(node, event)
        nodes.append(node)
    return nodes


def _event_of(graph: LearnedPlotGraph, node: str) -> str:
    return graph.node(node).event
