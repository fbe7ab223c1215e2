"""The trajectory tree (paper 4.2): every story of the corpus as a path from the root.

Built exactly as the paper says: for each story, walk from the root; an event found among the
current node's children moves there, else it is added as a new child and becomes the current
node. Every root-to-node path is a prefix of some story. Event importance is the share of
stories in the corpus that contain the event.

The tree also keeps each node's *support*: how many stories of the corpus pass through it
(the root's support is the corpus size). The paper's rule ignores it: one story is enough to
license a branch. :meth:`TrajectoryTree.pruned` drops the branches told by fewer than ``k``
stories, for corpora where single stories should not count.
"""

from __future__ import annotations

import json
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass, field

__all__ = ["TrajectoryTree", "check_min_support", "event_importance", "skipped_events",
           "told_events"]

ROOT = 0


def event_importance(stories: Iterable[Sequence[str]]) -> dict[str, float]:
    """The share of stories that contain each event (repeats within a story count once)."""
    stories = [tuple(s) for s in stories]
    if not stories:
        raise ValueError("event importance needs at least one story, got none")
    counts: dict[str, int] = {}
    for story in stories:
        for event in set(story):
            counts[event] = counts.get(event, 0) + 1
    return {event: counts[event] / len(stories) for event in sorted(counts)}


def told_events(events: Iterable[str], removed: Collection[str] = ()) -> list[str]:
    """A story's events as a tree without the ``removed`` ones tells them
    (:meth:`TrajectoryTree.without_event`): those left out, and an event then told again
    straight after itself told once."""
    told: list[str] = []
    for event in events:
        if event not in removed and (not told or told[-1] != event):
            told.append(event)
    return told


def skipped_events(stories: Iterable[Sequence[str]]) -> frozenset[str]:
    """The events some storyteller skips: ``E`` such that one story tells ``A, E, B`` in a
    row and another tells ``A, B`` in a row (or ends right after ``A``, or begins at ``B``,
    where the other story begins with ``E`` or ends with it)."""
    told, adjacent = set(), set()
    for story in stories:
        padded = (None, *story, None)  # None: the story's start or end
        adjacent.update(zip(padded, padded[1:], strict=False))
        told.update(zip(padded, padded[1:], padded[2:], strict=False))
    return frozenset(e for a, e, b in told if (a, b) in adjacent and e is not None)


def check_min_support(min_support: object) -> None:
    """Refuse a ``min_support`` that is not a positive whole number of stories."""
    if isinstance(min_support, bool) or not isinstance(min_support, int) or min_support < 1:
        raise ValueError(f"min_support must be a positive whole number of stories, got "
                         f"{min_support!r}")


@dataclass
class TrajectoryTree:
    """A rooted tree of story events; node 0 is the root (no event)."""

    events: list[str | None] = field(default_factory=lambda: [None])
    parents: list[int] = field(default_factory=lambda: [-1])
    children: list[list[int]] = field(default_factory=lambda: [[]])
    importance: dict[str, float] = field(default_factory=dict)
    """Event -> share of the original corpus's stories containing it."""
    support: list[int] = field(default_factory=lambda: [0])
    """Node -> how many stories of the corpus pass through it (the root: all of them)."""

    @classmethod
    def from_stories(cls, stories: Iterable[Sequence[str]]) -> TrajectoryTree:
        """Build the tree of a corpus (each story a sequence of event names)."""
        stories = [tuple(s) for s in stories]
        tree = cls(importance=event_importance(stories))
        for story in stories:
            node = ROOT
            tree.support[ROOT] += 1
            for event in story:
                found = tree.child(node, event)
                node = found if found is not None else tree.add_child(node, event)
                tree.support[node] += 1
        return tree

    def add_child(self, parent: int, event: str) -> int:
        """Append a new child of ``parent`` for ``event``; return its number."""
        self.events.append(event)
        self.parents.append(parent)
        self.children.append([])
        self.support.append(0)
        self.children[parent].append(len(self.events) - 1)
        return len(self.events) - 1

    def child(self, node: int, event: str) -> int | None:
        """The child of ``node`` whose event is ``event``, if any."""
        for c in self.children[node]:
            if self.events[c] == event:
                return c
        return None

    @property
    def n_nodes(self) -> int:
        """Number of nodes, the root not counted."""
        return len(self.events) - 1

    def is_leaf(self, node: int) -> bool:
        """Whether ``node`` has no children."""
        return not self.children[node]

    def path(self, node: int) -> list[str]:
        """The events from the root to ``node``."""
        out = []
        while node != ROOT:
            out.append(self.events[node])
            node = self.parents[node]
        return out[::-1]

    def follow(self, events: Iterable[str]) -> int | None:
        """The node reached by following ``events`` from the root, or None if it leaves the tree."""
        node = ROOT
        for event in events:
            found = self.child(node, event)
            if found is None:
                return None
            node = found
        return node

    def is_story(self, events: Iterable[str]) -> bool:
        """Whether ``events`` is a root-to-leaf path."""
        node = self.follow(events)
        return node is not None and node != ROOT and self.is_leaf(node)

    def leaves(self) -> list[int]:
        """Every leaf, in node order."""
        return [n for n in range(1, len(self.events)) if self.is_leaf(n)]

    def node_paths(self) -> list[list[int]]:
        """Every root-to-leaf path as node numbers (root excluded), in tree order."""
        out, stack = [], [(ROOT, [])]
        while stack:
            node, path = stack.pop()
            if node != ROOT and self.is_leaf(node):
                out.append(path)
            stack.extend((c, [*path, c]) for c in reversed(self.children[node]))
        return out

    def without_event(self, event: str) -> TrajectoryTree:
        """The tree with every node of ``event`` removed (paper 6.1).

        A removed node's children join its parent; siblings that then share an event merge,
        recursively, and so does a child that then tells its parent's event (a story's
        "left home", an unmatched "said Joe", "left home" again tells leaving home once: two
        nodes would pay an agent for going out, in and out again). Importance stays that of
        the original corpus.
        """
        return self._rebuilt([e == event for e in self.events], join_repeats=True)

    def without_node(self, node: int) -> TrajectoryTree:
        """The tree with one node removed, its children joined to its parent and merged."""
        return self.without_nodes((node,))

    def without_nodes(self, nodes: Iterable[int]) -> TrajectoryTree:
        """The tree with every node in ``nodes`` (numbers of *this* tree) removed at once.

        As :meth:`without_node`, in one pass: removing in one go keeps every number meaning
        the same node, which it would not after a first removal renumbered the tree.
        """
        nodes = frozenset(nodes)
        bad = sorted(n for n in nodes if not 1 <= n < len(self.events))
        if len(bad) == 1:
            raise ValueError(f"node {bad[0]} is not a node of this tree (1-{self.n_nodes})")
        if bad:
            raise ValueError(f"nodes {', '.join(map(str, bad))} are not nodes of this tree "
                             f"(1-{self.n_nodes})")
        return self._rebuilt([n in nodes for n in range(len(self.events))])

    def pruned(self, min_support: int) -> TrajectoryTree:
        """The tree without the branches told by fewer than ``min_support`` stories.

        A node whose support is below ``min_support`` goes with everything below it (support
        never grows down the tree); a node left without children where no story ends goes
        too (two thin branches after "Get Examined" would leave a story that stops
        mid-examination). Importance stays that of the original corpus; 1 keeps every node
        (the paper's rule).
        """
        check_min_support(min_support)
        keep = [True] + [self.support[n] >= min_support for n in range(1, len(self.events))]
        for node in range(len(self.events) - 1, 0, -1):  # children before their parents
            ends_here = self.support[node] - sum(self.support[c] for c in self.children[node])
            if keep[node] and not ends_here and not any(keep[c] for c in self.children[node]):
                keep[node] = False
        tree = TrajectoryTree(importance=dict(self.importance), support=[self.support[ROOT]])
        kept = {ROOT: ROOT}
        for node in range(1, len(self.events)):
            if keep[node] and keep[self.parents[node]]:
                kept[node] = tree.add_child(kept[self.parents[node]], self.events[node])
                tree.support[kept[node]] = self.support[node]
        return tree

    def _rebuilt(self, removed: Sequence[bool], join_repeats: bool = False) -> TrajectoryTree:
        """The tree without the nodes ``n`` where ``removed[n]``, their children joined to
        their parent and same-event siblings merged; with ``join_repeats``, a node that then
        tells its parent's event joins the parent too."""
        # As re-inserting every root-to-leaf path (in tree order) without the removed nodes:
        # children join their grandparent and same-event siblings merge at every depth. A
        # path reaches a node's image from its parent's, whichever path it is, and the first
        # path through a node is met in pre-order: so each node is visited once, in
        # pre-order, and its image made when its (parent's image, event) is new.
        events, parents, children, support = (self.events, self.parents, self.children,
                                              self.support)
        new_events: list[str | None] = [None]
        new_parents = [-1]
        new_children: list[list[int]] = [[]]
        new_support = [support[ROOT]]
        child: dict[tuple[int, str | None], int] = {}
        image = [ROOT] * len(events)
        stack = children[ROOT][::-1]
        while stack:
            n = stack.pop()
            parent = image[parents[n]]
            if removed[n] or (join_repeats and parent != ROOT and new_events[parent] == events[n]):
                image[n] = parent  # its stories stay with its parent (they passed through it)
            else:
                key = (parent, events[n])
                made = child.get(key)
                if made is None:
                    made = child[key] = len(new_events)
                    new_events.append(events[n])
                    new_parents.append(parent)
                    new_children.append([])
                    new_support.append(0)
                    new_children[parent].append(made)
                image[n] = made
                new_support[made] += support[n]  # merged siblings add their supports
            stack.extend(children[n][::-1])
        return TrajectoryTree(new_events, new_parents, new_children, dict(self.importance),
                              new_support)

    def to_dict(self) -> dict:
        """A JSON-ready nested form: ``{"event", "children": [...]}`` from the root."""
        def build(node: int) -> dict:
            return {"node": node, "event": self.events[node], "support": self.support[node],
                    "children": [build(c) for c in self.children[node]]}
        return {"nodes": self.n_nodes, "importance": self.importance, "root": build(ROOT)}

    def to_json(self) -> str:
        """The tree as JSON text."""
        return json.dumps(self.to_dict(), indent=1)

    def to_dot(self) -> str:
        """The tree in Graphviz DOT."""
        lines = ["digraph trajectory_tree {", "  node [shape=box, fontsize=10];",
                 '  n0 [label="(start)"];']
        for node in range(1, len(self.events)):
            label = str(self.events[node]).replace('"', '\\"')
            lines.append(f'  n{node} [label="{label}"];')
            lines.append(f"  n{self.parents[node]} -> n{node};")
        lines.append("}")
        return "\n".join(lines) + "\n"
