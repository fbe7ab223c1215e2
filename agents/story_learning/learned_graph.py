"""A plot graph learned from written stories, and the clean corpus it allows.

The graph's nodes are *tellings* of learned events: an event's first telling in a story is
the node named as the event; a second telling in the same story (a second examination, a
second refusal) is the node ``"<event> (2)"``, and so on. Without this a story of two
examinations would lose its second one. Consecutive sentences of one event are one telling.

A story is allowed when it tells no two events that exclude each other and tells every pair
of nodes in the order of the precedence links (their transitive closure: a link A -> B and
B -> C put A before C in a story that skips B). Storytellers skip steps, so no node is
required; the clean corpus is the allowed stories, with the sentences their authors wrote.

Written as the project's plot-graph file (:mod:`agents.stories.plot_graph`), each node is a
scene of one event, with the event's most common sentence; the tellings are the orderings of
the clean corpus with how many stories told each, and ``untold_orderings = "allowed"`` says
that the graph allows more orderings than were told (any told one with a step skipped).
"""

from __future__ import annotations

import json
import re
from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import tomlkit

from agents.stories.corpus import Story, StoryEvent
from agents.story_learning.events import EventClustering

if TYPE_CHECKING:
    from agents.story_learning.ordering_config import Exclusion, OrderingConfig, PrecedenceLink

__all__ = ["DroppedStory", "GraphNode", "KeptStory", "LearnedPlotGraph", "LeftOut", "Telling",
           "graph_nodes", "tellings_of"]


@dataclass(frozen=True)
class GraphNode:
    """One node: the ``telling``-th telling of ``event`` in a story."""

    name: str
    event: str
    telling: int
    scene: str
    """Its scene name in the plot-graph file."""
    sentence: str
    """The event's most common sentence (the scene's sentence)."""


class Telling(NamedTuple):
    """One telling of an event in one story."""

    node: str
    event: str
    number: int
    """1 for the event's first telling in the story, 2 for its second, ..."""
    text: str
    """Its sentences, joined."""


@dataclass(frozen=True)
class KeptStory:
    """A story of the clean corpus: its nodes and, per node, the sentences that told it."""

    story: str
    nodes: tuple[str, ...]
    sentences: tuple[str, ...]


@dataclass(frozen=True)
class DroppedStory:
    """A story the graph does not allow, and why."""

    story: str
    reason: str


@dataclass(frozen=True)
class LeftOut:
    """A telling left out of a story that the graph allows without it: the story is kept, and
    the sentences of that telling are in its event but not in the clean corpus."""

    story: str
    node: str
    text: str
    reason: str
    """Why the story was not allowed with it."""


def tellings_of(clustering: EventClustering) -> dict[str, tuple[Telling, ...]]:
    """Story id -> its tellings in order: consecutive sentences of one event are one
    telling; a later telling of an event is the node ``"<event> (k)"``."""
    event_of = clustering.event_of()
    result = {}
    for story in clustering.corpus.stories:
        runs: list[tuple[str, list[str]]] = []
        for sentence in story.sentences:
            event = event_of.get(sentence.id)
            if event is None:
                continue
            if runs and runs[-1][0] == event:
                runs[-1][1].append(sentence.text)
            else:
                runs.append((event, [sentence.text]))
        seen: Counter[str] = Counter()
        tellings = []
        for event, texts in runs:
            seen[event] += 1
            name = event if seen[event] == 1 else f"{event} ({seen[event]})"
            tellings.append(Telling(name, event, seen[event], " ".join(texts)))
        result[story.id] = tuple(tellings)
    return result


def graph_nodes(tellings: dict[str, tuple[Telling, ...]]) -> tuple[GraphNode, ...]:
    """The nodes of some tellings, in order of first appearance, each with a distinct scene
    name and its most common sentence."""
    texts: dict[str, Counter[str]] = {}
    first: dict[str, Telling] = {}
    for told in tellings.values():
        for telling in told:
            texts.setdefault(telling.node, Counter())[telling.text] += 1
            first.setdefault(telling.node, telling)
    scenes: set[str] = set()
    nodes = []
    for name, counter in texts.items():
        scene, k = _slug(name), 2
        while scene in scenes:
            scene, k = f"{_slug(name)}_{k}", k + 1
        scenes.add(scene)
        nodes.append(GraphNode(name, first[name].event, first[name].number, scene,
                               counter.most_common(1)[0][0]))
    return tuple(nodes)


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_") or "event"


@dataclass(frozen=True)
class LearnedPlotGraph:
    """Nodes, precedence, exclusions and optional events learned from one clustering."""

    clustering: EventClustering
    config: OrderingConfig
    nodes: tuple[GraphNode, ...]
    """In order of first appearance in the corpus."""
    links: frozenset[tuple[str, str]]
    """The precedence links kept (after cycle breaking), before transitive reduction."""
    precedence: frozenset[tuple[str, str]]
    """The transitive reduction of ``links``: what is drawn and written."""
    order: frozenset[tuple[str, str]]
    """The transitive closure of ``links``: what a story must respect."""
    evidence: dict[tuple[str, str], PrecedenceLink]
    """The evidence of every kept link."""
    exclusions: frozenset[Exclusion]
    optional: frozenset[str]
    conditional: frozenset[str]
    kept: tuple[KeptStory, ...]
    dropped: tuple[DroppedStory, ...]
    rare: dict[str, int]
    """Nodes told in too few stories to learn an order or exclusion from, with how many told
    them: they are nodes of the graph without links, and stay in their stories."""
    left_out: tuple[LeftOut, ...] = ()
    """Tellings left out of their stories, one at most a story, so that the graph allows the
    rest (a sentence grounded as the wrong step makes an order no writer told)."""
    joined: tuple[KeptStory, ...] = ()
    """Stories joined at an uncertain outcome, one writer's beginning and another's ending
    (:mod:`agents.story_learning.joined_endings`), after the kept ones in the clean corpus;
    each named ``"<beginning's story> + <ending's story>"``."""

    def node(self, name: str) -> GraphNode:
        """The node called ``name``."""
        for node in self.nodes:
            if node.name == name:
                return node
        raise KeyError(f"no node {name!r}; nodes are {[n.name for n in self.nodes]}")

    def excluded_pairs(self) -> list[tuple[str, str]]:
        """The exclusions as sorted pairs, sorted."""
        return sorted(tuple(sorted(ex.events)) for ex in self.exclusions)

    def clean_corpus(self) -> list[Story]:
        """The allowed stories and then the joined ones, each event with the sentences its
        author wrote."""
        node_event = {n.name: n.event for n in self.nodes}
        scene = {n.name: n.scene for n in self.nodes}
        return [Story(tuple(StoryEvent(node_event[name], text)
                            for name, text in zip(story.nodes, story.sentences, strict=True)),
                      " > ".join(scene[name] for name in story.nodes))
                for story in (*self.kept, *self.joined)]

    def clean_corpus_jsonl(self) -> str:
        """The clean corpus in the corpus file format, each line also naming its story."""
        lines = []
        for i, (story, kept) in enumerate(zip(self.clean_corpus(), (*self.kept, *self.joined),
                                              strict=True), start=1):
            lines.append(json.dumps({"story": i, "written_story": kept.story,
                                     "ordering": story.ordering,
                                     "events": [[e.event, e.sentence] for e in story.events]},
                                    ensure_ascii=False))
        return "\n".join(lines) + "\n"

    def to_toml(self) -> str:
        """The graph in the project's plot-graph format (see the module docstring), written
        with tomlkit."""
        scene = {n.name: n.scene for n in self.nodes}
        document = tomlkit.document()
        for line in (
            "A plot graph learned from written stories by `quixote stories learn`",
            f"from {self.clustering.corpus.source}.",
            "",
            "Each scene is one learned event; an event told a second time in one story (a",
            "second examination) is a scene of its own, \"<event> (2)\". A scene's sentence is",
            "the event's most common one. The tellings are the clean corpus: every story the",
            "graph allows, grouped by ordering. The graph allows more orderings than were told",
            "(storytellers skip steps), hence untold_orderings = \"allowed\".",
            "Precedence is transitive and, as drawn, transitively reduced.",
        ):
            document.add(tomlkit.comment(line))
        document.add("untold_orderings", "allowed")
        scenes = tomlkit.table(is_super_table=True)
        for node in self.nodes:
            table = tomlkit.table()
            table.add("events", [[node.event, node.sentence]])
            scenes.add(node.scene, table)
        document.add("scenes", scenes)
        everywhere = [n.scene for n in self.nodes
                      if self.kept and all(n.name in s.nodes for s in self.kept)]
        constraints = tomlkit.table()
        constraints.add(tomlkit.comment("Scenes every story of the clean corpus tells."))
        constraints.add("required", everywhere)
        constraints.add(tomlkit.comment("Events that exclude each other (mutual information, "
                                        "told together less than chance)."))
        constraints.add("exclusive", [[scene[a], scene[b]] for a, b in self.excluded_pairs()])
        befores: dict[str, list[str]] = {}
        for a, b in sorted(self.precedence):
            befores.setdefault(a, []).append(b)
        precedence = tomlkit.array()
        precedence.multiline(True)
        for node in self.nodes:
            if node.name in befores:
                link = tomlkit.inline_table()
                link.update({"before": node.scene,
                             "after": sorted(scene[b] for b in befores[node.name])})
                precedence.append(link)
        constraints.add("precedence", precedence)
        document.add("constraints", constraints)
        optional = tomlkit.table()
        optional.add(tomlkit.comment("Optional events in Li et al.'s sense (mutually exclusive "
                                     "with a later event). The"))
        optional.add(tomlkit.comment("tellings already hold every skipped step, so nothing "
                                     "more is skipped."))
        optional.add("events", sorted({self.node(n).event for n in self.optional}))
        optional.add("skip_share", 0.0)
        optional.add("fully_told_share", 1.0)
        optional.add("seed", 0)
        document.add("optional", optional)
        told = Counter(story.nodes for story in self.kept)
        first: dict[tuple[str, ...], int] = {}
        for story in self.kept:
            first.setdefault(story.nodes, len(first))
        tellings = tomlkit.aot()
        for order in sorted(told, key=lambda o: (-told[o], first[o])):
            telling = tomlkit.table()
            telling.add("order", [scene[n] for n in order])
            telling.add("storytellers", told[order])
            tellings.append(telling)
        if tellings:
            document.add("tellings", tellings)
        return tomlkit.dumps(document)
