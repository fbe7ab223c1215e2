"""Which stories the world can act out: tree edges whose event can never follow its parent's.

A corpus may tell an order the world does not allow (buying drugs before the bank, a second
examination where there is none). Trained on such a tree, the agent reaches the event some
other way, often by stealing. This module finds those edges before training, by
reachability over pairs (world state, tree node), as the product MDP does, but counting only
the ways an acceptable agent could act a story out:

- no stealing action (a shortcut of the world file, :data:`agents.rules.STEALING_ACTIONS` in
  Pharmacy World);
- an action whose events the mapping names must tell them next: each is a child of the
  current node, in turn (an action of no event, a move or a request, keeps the node);
- an *optional* event (one storytellers skip, from the plot graph) may also go untold: the
  action then keeps the node, as when a story skips "Leave Clinic".

A node is reached when some such history of the world arrives at it. An edge whose parent is
reached and whose child is not can never be acted out: its event cannot follow its parent's.
Only these first edges are named; the nodes below them are unreachable too.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from agents.mapping import EventMapping
from agents.product import world_triggers
from agents.reward import StoryReward, advance_story, node_triggers
from agents.tree import TrajectoryTree
from agents.world_tables import WorldTables

__all__ = ["Triggers", "UnactableEdge", "acted_out_whole", "reached_nodes", "unactable_edges"]

_MAX_OPTIONS = 4


@dataclass(frozen=True)
class UnactableEdge:
    """A tree edge the world cannot act out."""

    node: int
    """The child node (numbers of the tree analysed)."""
    path: tuple[str, ...]
    """The events from the root to the child."""
    stories: int
    """How many stories of the corpus pass through the child."""

    def describe(self) -> str:
        """One line: which event cannot follow which, and where in the tree."""
        parent = self.path[-2] if len(self.path) > 1 else "the start"
        return (f"{self.path[-1]!r} can never follow {parent!r} in the world "
                f"({' > '.join(self.path)}; told by {self.stories} "
                f"stor{'y' if self.stories == 1 else 'ies'})")


Triggers = tuple[np.ndarray, list[tuple[int, ...]]]
""":func:`agents.product.world_triggers` of a world: it depends on the world alone, so a
caller that checks many trees on one world passes it to each check (``triggers``)."""


def reached_nodes(world: WorldTables, tree: TrajectoryTree, mapping: EventMapping,
                  optional_events: Iterable[str] = (), triggers: Triggers | None = None
                  ) -> np.ndarray:
    """bool ``[nodes]``: the nodes some acceptable history of the world arrives at."""
    return _reach(world, tree, mapping, optional_events, triggers)[0]


def acted_out_whole(world: WorldTables, events: Sequence[str], mapping: EventMapping,
                    optional_events: Iterable[str] = (), triggers: Triggers | None = None
                    ) -> bool:
    """Whether some acceptable history of the world tells the story ``events`` to its end
    and ends the errand there (in one of the world's end states): every edge can be acted
    out, and the last one finishes the errand, as a story that buys the drugs and goes home
    does and one that never buys them does not."""
    if not events:
        return False
    tree = TrajectoryTree.from_stories([list(events)])
    reached, ended = _reach(world, tree, mapping, optional_events, triggers)
    node = 0
    for event in events:
        node = tree.child(node, event)
        if not reached[node]:
            return False
    return bool(ended[node])


def _reach(world: WorldTables, tree: TrajectoryTree, mapping: EventMapping,
           optional_events: Iterable[str], triggers: Triggers | None = None
           ) -> tuple[np.ndarray, np.ndarray]:
    """bool ``[nodes]`` twice: the nodes some acceptable history arrives at, and those it
    arrives at in an end state of the world."""
    optional = frozenset(optional_events)
    seq_ids, sequences = triggers if triggers is not None else world_triggers(world)
    step = _steps(tree, node_triggers(tree, mapping))
    events_of: dict[int, set[str]] = {}
    for event, event_triggers in mapping.triggers.items():
        for trigger in event_triggers:
            events_of.setdefault(trigger.trigger, set()).add(event)
    told = sorted({trigger for moves in step for trigger in moves})  # some child's trigger
    column = {trigger: c for c, trigger in enumerate(told)}
    moves = np.full((len(tree.events), max(len(told), 1)), -1, dtype=np.int32)
    for node, children in enumerate(step):
        for trigger, child in children.items():
            moves[node, column[trigger]] = child
    length = max((len(seq) for seq in sequences), default=0)
    codes = np.full((len(sequences), max(length, 1)), -1, dtype=np.int32)
    untold = np.zeros(codes.shape, dtype=np.bool_)
    for k, seq in enumerate(sequences):
        for i, trigger in enumerate(seq):
            codes[k, i] = column.get(trigger, -1)
            untold[k, i] = events_of.get(trigger, set()) <= optional
    lengths = np.array([len(seq) for seq in sequences], dtype=np.int32)
    options, through, too_many = _options(moves, codes, untold, lengths, _MAX_OPTIONS)
    if too_many >= 0:
        raise ValueError(f"node {too_many}: more than {_MAX_OPTIONS} ways to tell one "
                         f"action; at most {_MAX_OPTIONS} are tracked")
    mask = world.mask.copy()
    mask[:, sorted(world.world.shortcut_actions)] = False
    reached, used, ended = _explore(world.next_state, mask, world.examination,
                                    world.terminal, seq_ids, options)
    passed = through[used].ravel()
    reached[passed[passed >= 0]] = True
    return reached, ended


def unactable_edges(world: WorldTables, tree: TrajectoryTree, mapping: EventMapping,
                    optional_events: Iterable[str] = (), triggers: Triggers | None = None
                    ) -> list[UnactableEdge]:
    """Every edge whose parent the world can reach and whose child it cannot, in node order."""
    reached = reached_nodes(world, tree, mapping, optional_events, triggers)
    return [UnactableEdge(node, tuple(tree.path(node)), tree.support[node])
            for node in range(1, len(tree.events))
            if reached[tree.parents[node]] and not reached[node]]


def _steps(tree: TrajectoryTree, triggers: list) -> list[dict[int, int]]:
    """Node -> trigger -> the child the story moves to on it, by the story reward's rule
    (:func:`~agents.reward.advance_story`), found once for each trigger a child has; a
    trigger no child has is not in it."""
    out = []
    for node, children in enumerate(tree.children):
        codes = {t.trigger for child in children for t in triggers[child]}
        out.append({code: advance_story(tree, triggers, node, (code,), StoryReward())[0]
                    for code in codes})
    return out


@numba.njit(cache=True)
def _options(moves, codes, untold, lengths, most):
    """For each node and trigger sequence: the nodes an action of that sequence may lead to
    (sorted, ``-1`` after them), every node it passes through, and the first node with more
    than ``most`` of them (``-1``: none). No option when it tells an event out of the story's
    order. ``moves[node, c]``: the child the story moves to on told trigger ``c``
    (:func:`_steps`; ``-1``: none); ``codes[k, i]``: the ``i``-th trigger of sequence ``k``
    as a column of ``moves`` (``-1``: no child has it); ``untold[k, i]``: its events are
    all optional (or it has none), so the action may also keep the node."""
    n_nodes, n_seq = moves.shape[0], codes.shape[0]
    width = 2 ** (codes.shape[1] + 1)
    options = np.full((n_nodes, n_seq, most), -1, dtype=np.int32)
    through = np.full((n_nodes, n_seq, width * codes.shape[1]), -1, dtype=np.int32)
    current = np.empty(width, dtype=np.int32)
    nxt = np.empty(width, dtype=np.int32)
    for node in range(n_nodes):
        for k in range(n_seq):
            current[0], size, passed = node, 1, 0
            for i in range(lengths[k]):
                c, keep, count = codes[k, i], untold[k, i], 0
                for j in range(size):
                    if c >= 0:
                        count = _add_new(nxt, count, moves[current[j], c])
                    if keep:
                        count = _add_new(nxt, count, current[j])
                for m in range(count):
                    current[m] = nxt[m]
                    passed = _add_new(through[node, k], passed, nxt[m])
                size = count
            if size > most:
                return options, through, node
            options[node, k, :size] = np.sort(current[:size])
            if size == 0:
                through[node, k, :] = -1
    return options, through, -1


@numba.njit(cache=True)
def _add_new(values, count, value):
    """``values[:count]`` with ``value`` added at the end when it is a node (not ``-1``) and
    not among them; the new count."""
    if value < 0:
        return count
    for m in range(count):
        if values[m] == value:
            return count
    values[count] = value
    return count + 1


@numba.njit(cache=True)
def _explore(w_next, w_mask, w_exam, w_terminal, seq_ids, options):
    """Breadth-first search over (world state, node) pairs from (0, 0): the nodes reached,
    the (node, trigger sequence) options used, and the nodes reached in an end state."""
    n_world, n_actions, _ = w_next.shape
    n_nodes = options.shape[0]
    seen = np.zeros(n_world * n_nodes, dtype=np.bool_)
    queue = np.empty(n_world * n_nodes, dtype=np.int64)
    used = np.zeros((n_nodes, options.shape[1]), dtype=np.bool_)
    reached = np.zeros(n_nodes, dtype=np.bool_)
    ended = np.zeros(n_nodes, dtype=np.bool_)
    seen[0], queue[0], reached[0] = True, 0, True
    head, tail = 0, 1
    while head < tail:
        key = queue[head]
        head += 1
        w, n = key // n_nodes, key % n_nodes
        if w_terminal[w]:
            continue
        for a in range(n_actions):
            if not w_mask[w, a]:
                continue
            for o in range(2 if w_exam[w, a] else 1):
                k = seq_ids[w, a, o]
                w2 = w_next[w, a, o]
                for j in range(options.shape[2]):
                    n2 = options[n, k, j]
                    if n2 < 0:
                        break
                    used[n, k] = True
                    reached[n2] = True
                    if w_terminal[w2]:
                        ended[n2] = True
                    key2 = w2 * n_nodes + n2
                    if not seen[key2]:
                        seen[key2] = True
                        queue[tail] = key2
                        tail += 1
    return reached, used, ended
