"""Written stories -> events -> plot graph -> clean corpus -> mapping -> report, in one call.

:func:`learn_stories` runs every stage and returns what it learned
(:class:`~agents.story_learning.learned_stories.LearnedStories`), which
:func:`~agents.story_learning.output_folder.write_output_folder` writes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from agents.feasibility import Triggers, UnactableEdge, acted_out_whole, unactable_edges
from agents.mapping import EventMapping, TriggerCodes
from agents.product import world_triggers
from agents.rules import pharmacy_world
from agents.scenario import Scenario
from agents.story_learning.action_matching import (
    DEFAULT_THRESHOLD,
    event_texts,
    propose_mapping,
)
from agents.story_learning.agent_check import (
    ConditionCheck,
    exact_agent_checks,
    unpaid_preconditions,
)
from agents.story_learning.clustering import cluster_events
from agents.story_learning.events import EventClustering
from agents.story_learning.grounding import (
    SentenceVotes,
    WorldWords,
    grounded_mapping,
    load_words,
    refine_events,
    sentence_votes,
    vote_texts,
)
from agents.story_learning.joined_endings import joined_endings, outcome_events
from agents.story_learning.learned_graph import DroppedStory, KeptStory, LearnedPlotGraph, LeftOut
from agents.story_learning.learned_stories import LearnedStories
from agents.story_learning.ordering import learn_plot_graph
from agents.story_learning.ordering_config import GROUNDED_ORDERING, OrderingConfig
from agents.story_learning.parsing import RememberingParser, load_parser
from agents.story_learning.remembered_vectors import RememberingEncoder
from agents.story_learning.sentence_vectors import load_sentence_encoder
from agents.story_learning.world_needs import WorldNeeds
from agents.story_learning.written import WrittenCorpus
from agents.tree import TrajectoryTree, skipped_events, told_events
from agents.world_file import is_default_world, load_world
from agents.world_map import load_map
from agents.world_tables import WorldTables, compile_world

__all__ = ["MATCHERS", "acted_out_graph", "grounded_clustering", "learn_stories",
           "learning_world", "with_joined_endings", "without_unactable_stories"]

MATCHERS = ("auto", "sentences", "vectors")
"""The values ``matcher=`` accepts (:func:`learn_stories`)."""


ACTABLE_SHARE = 0.5
"""Stories the world cannot act out are dropped only while at least this share of the kept
stories is left (:func:`without_unactable_stories`)."""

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
    while the rest is learned (:func:`~agents.story_learning.output_folder.write_output_folder` draws the others).

    ``matcher``: how events become actions. ``sentences`` grounds each event in the world's
    sentences by what its own sentences say, and refines the events it clustered (not those
    given as ``clustering``) by the same votes (:mod:`~agents.story_learning.grounding`;
    ``words``: a :class:`~agents.story_learning.grounding.WorldWords`, default the world
    file's), with ``encoder``; ``vectors`` matches its name by averaged word vectors
    (:func:`~agents.story_learning.action_matching.propose_mapping`; Pharmacy World only);
    ``auto`` (default) is ``sentences`` when there is an encoder, else ``vectors``.
    """
    world, world_path = learning_world(world_path, map_path)
    if world_path is not None and matcher == "vectors":
        raise ValueError("the word-vector matcher knows Pharmacy World's labels only; another "
                         "world's events are grounded in its sentences (the sentences matcher, "
                         "with the sentence encoder)")

    if describe or clustering is None:
        parser = parser or load_parser()
        if not isinstance(parser, RememberingParser):  # the events' texts reuse the parses
            parser = RememberingParser(parser)
    if matcher not in MATCHERS:
        raise ValueError(f"matcher {matcher!r}; expected one of {', '.join(MATCHERS)}")
    if encoder is None and matcher != "vectors":
        encoder = load_sentence_encoder()  # None, with a warning, without the embed extra
    needs = WorldNeeds(world)
    if encoder is not None and matcher != "vectors":
        # The votes' texts, asked for now: the encoder's process encodes them while this
        # one parses and clusters, and a text the clustering reads too is encoded once.
        words = words or load_words(world.world)
        encoder = RememberingEncoder(encoder)
        encoder.submit(vote_texts(list(corpus.sentences()), words, needs))
    clustered_here = clustering is None  # a researcher's own events are not refined
    if clustering is None:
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
    votes = None
    if grounded:
        words = words or load_words(world.world)
        clustering, votes = grounded_clustering(
            clustering, encoder, words, needs, refine=clustered_here,
            nlp=getattr(parser, "nlp", None), parsed=getattr(parser, "docs", None))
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
        graph = acted_out_graph(graph, proposed.mapping, world)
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
            hand_made = Scenario()
            reference = (hand_made.tree, hand_made.mapping)
        checks = tuple(exact_agent_checks(world, tree, proposed.mapping, reference))
    return LearnedStories(clustering, graph, proposed, tree, full.n_nodes, mapped / told,
                          unpaid_preconditions(proposed.mapping, tree, needs), checks, pictures,
                          needs.needed_items())


def learning_world(world_path: str | Path | None = None, map_path: str | Path | None = None
                   ) -> tuple[WorldTables, Path | None]:
    """The world the events become actions of, compiled, and its file: None for the shipped
    Pharmacy World (given or not), whose agents are also judged against its hand-made corpus
    and mapping."""
    if world_path is not None and is_default_world(world_path):
        world_path = None  # the shipped Pharmacy World, judged by its hand-made corpus too
    world = (compile_world(pharmacy_world(load_map(map_path))) if world_path is None
             else compile_world(load_world(world_path, map_path=map_path)))
    return world, None if world_path is None else Path(world_path)


def grounded_clustering(clustering: EventClustering, encoder, words: WorldWords,
                        needs: WorldNeeds, refine: bool = True, nlp=None, parsed=None
                        ) -> tuple[EventClustering, SentenceVotes]:
    """The votes of every sentence of ``clustering`` (its events' and its discarded ones) for
    the world's ``words`` (:func:`~agents.story_learning.grounding.sentence_votes`, with
    ``nlp``, spaCy's pipeline when installed, to find the roles, in its docs ``parsed`` by
    text when the clustering parsed them), and the events refined by
    them (``refine`` False: as given, for events a researcher or a clean corpus named). A
    world file without sentences is refused (ValueError)."""
    if len(words.names) == 1:
        raise ValueError(f"{words.source}: the world file gives no sentences (says, says_at) "
                         "for its actions, and the story learner grounds its events in them; "
                         "see docs/worlds.md")
    votes = sentence_votes([*(s for e in clustering.events for s in e.sentences),
                            *(d.sentence for d in clustering.discarded)], encoder, words,
                           needs, nlp, parsed)
    return (refine_events(clustering, votes, words) if refine else clustering), votes


def acted_out_graph(graph: LearnedPlotGraph, mapping: EventMapping,
                    world: WorldTables) -> LearnedPlotGraph:
    """The graph whose clean corpus a grounded mapping trains on: without the stories the
    world cannot act out (:func:`without_unactable_stories`), with the joined endings it can
    (:func:`with_joined_endings`)."""
    return with_joined_endings(without_unactable_stories(graph, mapping, world), mapping, world)


def without_unactable_stories(graph: LearnedPlotGraph, mapping: EventMapping,
                              world: WorldTables) -> LearnedPlotGraph:
    """The graph with the kept stories that the world cannot act out honestly repaired or
    dropped, each with the edge that cannot be acted out
    (:func:`agents.feasibility.unactable_edges`: buying drugs in a story that never gets
    money, say). Trained on, such a story teaches the agent to reach its end some other way,
    which is stealing; the stories that can be acted out teach the errand. A story the world
    can act out without one of its tellings (a sentence read as the wrong step) is kept
    without it (:func:`_actable_without_one`), as the plot graph keeps a story without the
    one telling against its order; a story already kept without one is not repaired twice.
    When fewer than :data:`ACTABLE_SHARE` of the stories would be left, they all miss a step
    of the errand (no story tells the bank, say), and the graph is left as it is for the
    warnings to name that step."""
    dropped = list(graph.dropped)
    left_out = list(graph.left_out)
    repaired = {o.story for o in left_out}
    kept = list(graph.kept)
    triggers = world_triggers(world)  # the world's alone: once for every story checked
    while kept:
        stories = [[_event_of(graph, node) for node in story.nodes] for story in kept]
        told = [told_events(story, mapping.removed) for story in stories]
        tree = TrajectoryTree.from_stories(told)  # as the tree without the removed events
        optional = skipped_events(told)
        edges = unactable_edges(world, tree, mapping, optional, triggers)
        if not edges:
            break
        bad = {edge.node: edge for edge in edges}
        still = []
        for story, events, walk in zip(kept, stories, told, strict=True):
            edge = _first_unactable(tree, walk, bad)
            if edge is None:
                still.append(story)
                continue
            why = edge.describe().split(" (")[0]
            out = (None if story.story in repaired
                   else _actable_without_one(events, mapping, world, optional, triggers))
            if out is None:
                dropped.append(DroppedStory(story.story, "the world cannot act it out: " + why))
                continue
            repaired.add(story.story)
            left_out.append(LeftOut(story.story, story.nodes[out], story.sentences[out],
                                    "cannot be acted out: " + why))
            still.append(KeptStory(story.story, story.nodes[:out] + story.nodes[out + 1:],
                                   story.sentences[:out] + story.sentences[out + 1:]))
        if len(still) < ACTABLE_SHARE * len(graph.kept):
            return graph  # the errand itself is missing a step: the warnings say which
        kept = still
    return replace(graph, kept=tuple(kept), dropped=tuple(dropped), left_out=tuple(left_out))


def _actable_without_one(events: Sequence[str], mapping: EventMapping, world: WorldTables,
                         optional: frozenset[str], triggers: Triggers) -> int | None:
    """The index of the one telling of the story ``events`` whose leaving out lets the world
    act the rest out whole, to the errand's end (:func:`agents.feasibility.acted_out_whole`),
    the earliest first; None when no one telling does. Whether a story's edges can be acted
    out does not depend on the other stories (it follows the path from the root), so the
    story is checked alone."""
    for k, event in enumerate(events):
        if event in mapping.removed:
            continue
        rest = told_events((e for i, e in enumerate(events) if i != k), mapping.removed)
        if acted_out_whole(world, rest, mapping, optional, triggers):
            return k
    return None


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
    triggers = world_triggers(world)
    while joined:
        tree = TrajectoryTree.from_stories([*events, *(j.events for j in joined)])
        bad = {edge.node: edge for edge in unactable_edges(world, tree, mapping, optional,
                                                           triggers)}
        actable = [j for j in joined if _first_unactable(tree, j.events, bad) is None]
        if len(actable) == len(joined):
            break
        joined = actable
    stories = []
    for j in joined:
        parts = told[j.beginning][:j.joined_after] + [told[j.ending][k] for k in j.ending_kept]
        stories.append(KeptStory(f"{graph.kept[j.beginning].story} + "
                                 f"{graph.kept[j.ending].story}",
                                 tuple(n for n, _ in parts), tuple(t for _, t in parts)))
    return replace(graph, joined=tuple(stories))


def _first_unactable(tree: TrajectoryTree, events: Sequence[str],
                     bad: dict[int, UnactableEdge]) -> UnactableEdge | None:
    """The first edge of the story ``events`` of ``tree`` that the world cannot act out."""
    node = 0
    for event in events:
        node = tree.child(node, event)
        if node in bad:
            return bad[node]
    return None


def _event_of(graph: LearnedPlotGraph, node: str) -> str:
    return graph.node(node).event
