"""How learned events are ordered, which exclude each other, and which are optional.

The method of Li et al. (2012, 2013), on the event sequences of the stories:

- **Precedence** A -> B: over the ``n`` stories that tell both, ``k`` tell A before B. The
  link's confidence is ``1 - P(Bin(n, 0.5) >= k)``: how unlikely ``k`` or more would be if
  the storytellers put the two in a random order. A link is kept when its confidence reaches
  :attr:`OrderingConfig.precedence_confidence` *and* at least
  :attr:`OrderingConfig.precedence_share` of those stories agree, and (when set) at most
  :attr:`OrderingConfig.max_reverse` tell the reverse. (The share and the reverse are our
  addition: with many stories a 58/42 split is "confident", yet storytellers who go to the
  bank before or after the clinic follow no rule. The shipped corpus has such a pair: bank
  before the clinic's prescription in 39 of 67 stories, confidence 0.97.) Cycles are then
  broken at their least confident link (a chain whose ends the stories often tell the other
  way round counts as a cycle: :func:`learn_precedence`), and the drawn graph is the
  transitive reduction.
- **Mutual exclusion**: events whose presence in a story carries mutual information above
  :attr:`OrderingConfig.exclusion_threshold` (bits) and that are told together less often
  than chance would have it. We also require that they are seldom told together at all (at
  most :attr:`OrderingConfig.exclusion_together` of the stories of the rarer one): events of
  one branch of a plot are told together less than chance too (a refused prescription and a
  received one, in the stories of a second examination), and excluding them would drop
  every story that tells them.
- **Optional events**: when two mutually exclusive events are also ordered, the earlier one
  is optional and the later one conditional, unless the earlier one excludes another event
  that has a path to the later one.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from agents.stories.plot_graph import reachability, transitive_closure
from agents.story_learning.events import EventClustering
from agents.story_learning.learned_graph import (
    DroppedStory,
    KeptStory,
    LearnedPlotGraph,
    LeftOut,
    Telling,
    graph_nodes,
    tellings_of,
)
from agents.story_learning.ordering_config import (
    Exclusion,
    OrderingConfig,
    PrecedenceLink,
)

__all__ = [
    "closure",
    "learn_exclusions",
    "learn_optional",
    "learn_plot_graph",
    "learn_precedence",
    "precedence_links",
    "transitive_reduction",
]


def _positions(sequences: Mapping[str, Sequence[str]]) -> list[dict[str, int]]:
    """Per story, each event's first place."""
    out = []
    for story in sequences.values():
        first: dict[str, int] = {}
        for i, event in enumerate(story):
            first.setdefault(event, i)
        out.append(first)
    return out


def precedence_links(sequences: Mapping[str, Sequence[str]]) -> dict[tuple[str, str], PrecedenceLink]:
    """The evidence for every ordered pair of events told together (an event told twice
    counts at its first place)."""
    counts: dict[tuple[str, str], int] = {}
    together: dict[frozenset[str], int] = {}
    for first in _positions(sequences):
        events = sorted(first)
        for i, a in enumerate(events):
            for b in events[i + 1:]:
                together[frozenset((a, b))] = together.get(frozenset((a, b)), 0) + 1
                pair = (a, b) if first[a] < first[b] else (b, a)
                counts[pair] = counts.get(pair, 0) + 1
    links = {}
    for pair, n in together.items():
        a, b = sorted(pair)
        for before, after in ((a, b), (b, a)):
            links[(before, after)] = PrecedenceLink(before, after, counts.get((before, after), 0),
                                                    n)
    return links


def _successors(edges: Iterable[tuple[str, str]]) -> dict[str, list[str]]:
    """Node -> the nodes its edges lead to, sorted (so that every walk is deterministic)."""
    successors: dict[str, list[str]] = {}
    for a, b in sorted(edges):
        successors.setdefault(a, []).append(b)
    return successors


def _find_cycle(successors: Mapping[str, Sequence[str]]) -> list[tuple[str, str]] | None:
    """One cycle of the directed graph as its edges, or None (depth-first, deterministic).
    Ours: scipy's csgraph finds strongly connected components, not the edges of a cycle."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[tuple[str, str]] | None:
        state[node] = 1
        path.append(node)
        for nxt in successors.get(node, ()):
            if state.get(nxt) == 1:
                cycle = path[path.index(nxt):] + [nxt]
                return list(zip(cycle, cycle[1:], strict=False))
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for start in sorted(successors):
        if start not in state:
            found = visit(start)
            if found:
                return found
    return None


def _path(successors: Mapping[str, Sequence[str]], start: str,
          end: str) -> list[tuple[str, str]]:
    """The edges of one shortest path from ``start`` to ``end``: scipy's
    :func:`~scipy.sparse.csgraph.breadth_first_order`, which takes each node's successors in
    the order of the nodes' sorted names (deterministic)."""
    # scipy.sparse takes 0.2 s to import, and only a chain that contradicts the stories asks
    from scipy.sparse import csgraph, csr_array

    names = sorted({start, end, *successors, *(n for after in successors.values()
                                               for n in after)})
    index = {name: i for i, name in enumerate(names)}
    adjacency = np.zeros((len(names), len(names)), dtype=bool)
    for a, after in successors.items():
        adjacency[index[a], [index[b] for b in after]] = True
    _, came = csgraph.breadth_first_order(csr_array(adjacency), index[start],
                                          return_predecessors=True)
    path = []
    node = index[end]
    while node != index[start]:
        path.append((names[came[node]], names[node]))
        node = came[node]
    return path[::-1]


def learn_precedence(sequences: Mapping[str, Sequence[str]],
                     config: OrderingConfig | None = None) -> frozenset[tuple[str, str]]:
    """The (before, after) links kept by confidence and share, cycles broken at their least
    confident link (ties: the smaller share, then the first pair in sorted order); before
    transitive reduction.

    A chain of links is a cycle too when the stories that tell both its ends put them in its
    order less often than ``precedence_share`` (A -> B -> C while C comes before A in a third
    of the stories telling both: storytellers who skip B where it would come late make such
    chains); it is broken the same way. Without this the transitive order would drop every
    story that tells C first. (When C -> A is itself a confident link, the cycle it closes was
    already broken at its least confident link, and that stands.)
    """
    config = config or OrderingConfig()
    links = precedence_links(sequences)
    confident = {pair for pair, link in links.items()
                 if link.confidence >= config.precedence_confidence
                 and link.share >= config.precedence_share
                 and (config.max_reverse is None or link.n - link.k <= config.max_reverse)}
    kept = set(confident)
    names = sorted({name for pair in links for name in pair})
    index = {name: i for i, name in enumerate(names)}
    # contradicted[i, j]: were i -> j implied by a chain, the stories would contradict it (a
    # pair told in order less often than the share, whose reverse is not itself confident).
    contradicted = np.zeros((len(names), len(names)), dtype=bool)
    for (a, b), link in links.items():
        reversed_often = config.max_reverse is not None and link.n - link.k > config.max_reverse
        if (link.share < config.precedence_share or reversed_often) and (b, a) not in confident:
            contradicted[index[a], index[b]] = True

    successors = _successors(kept)

    def drop_weakest(pairs: list[tuple[str, str]]) -> None:
        a, b = min(pairs, key=lambda pair: (links[pair].confidence, links[pair].share, pair))
        kept.discard((a, b))
        successors[a].remove(b)

    while (cycle := _find_cycle(successors)) is not None:
        drop_weakest(cycle)
    while True:  # acyclic now, and dropping links makes no cycle
        _, reach = reachability(kept, names)
        for a, b in kept:
            reach[index[a], index[b]] = False  # implied by a chain only
        rows, cols = np.nonzero(reach & contradicted)
        if not len(rows):
            return frozenset(kept)
        _, (start, end) = min((links[names[i], names[j]].share, (names[i], names[j]))
                              for i, j in zip(rows.tolist(), cols.tolist(), strict=True))
        drop_weakest(_path(successors, start, end))


def closure(edges: Iterable[tuple[str, str]]) -> frozenset[tuple[str, str]]:
    """Every (a, b) with a path from a to b (the plot graph's own rule)."""
    return transitive_closure(edges)


def transitive_reduction(edges: Iterable[tuple[str, str]]) -> frozenset[tuple[str, str]]:
    """The links of a DAG that no longer path implies. Ours: scipy's csgraph has no
    transitive reduction."""
    edges = frozenset(edges)
    reach = closure(edges)
    successors: dict[str, set[str]] = {}
    for a, b in edges:
        successors.setdefault(a, set()).add(b)
    return frozenset(
        (a, b) for a, b in edges
        if not any((c, b) in reach for c in successors[a] if c != b)
    )


def _mutual_information(n_ab: int, n_a: int, n_b: int, total: int) -> float:
    """Mutual information (bits) of two binary presence variables from their counts."""
    cells = ((n_ab, n_a, n_b), (n_a - n_ab, n_a, total - n_b),
             (n_b - n_ab, total - n_a, n_b), (total - n_a - n_b + n_ab, total - n_a, total - n_b))
    mi = 0.0
    for joint, row, column in cells:
        if joint:
            mi += joint / total * math.log2(joint * total / (row * column))
    return mi


def learn_exclusions(sequences: Mapping[str, Sequence[str]],
                     config: OrderingConfig | None = None) -> frozenset[Exclusion]:
    """The pairs of events that exclude each other (see the module docstring)."""
    config = config or OrderingConfig()
    present = [set(story) for story in sequences.values()]
    total = len(present)
    if not total:
        return frozenset()
    count: dict[str, int] = {}
    for events in present:
        for e in events:
            count[e] = count.get(e, 0) + 1
    names = sorted(count)
    found = set()
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            n_ab = sum(1 for events in present if a in events and b in events)
            if n_ab * total >= count[a] * count[b]:
                continue  # together at least as often as chance
            if n_ab > config.exclusion_together * min(count[a], count[b]):
                continue
            mi = _mutual_information(n_ab, count[a], count[b], total)
            if mi > config.exclusion_threshold:
                found.add(Exclusion(frozenset((a, b)), mi, n_ab))
    return frozenset(found)


def learn_optional(precedence: Iterable[tuple[str, str]],
                   exclusions: Iterable[Exclusion]) -> tuple[frozenset[str], frozenset[str]]:
    """(optional events, conditional events) by Li et al.'s rule (module docstring)."""
    reach = closure(precedence)
    excludes: dict[str, set[str]] = {}
    for ex in exclusions:
        a, b = sorted(ex.events)
        excludes.setdefault(a, set()).add(b)
        excludes.setdefault(b, set()).add(a)
    optional, conditional = set(), set()
    for earlier, others in excludes.items():
        for later in others:
            if (earlier, later) not in reach:
                continue
            alternative = any((c, later) in reach for c in others if c != later)
            if not alternative:
                optional.add(earlier)
                conditional.add(later)
    return frozenset(optional), frozenset(conditional)


def _story_verdict(nodes: Sequence[str], order: frozenset[tuple[str, str]],
                   excluded: set[frozenset[str]]) -> str:
    """Why the graph does not allow a story (empty: it does)."""
    if not nodes:
        return "no sentence of the story joined an event"
    for i, a in enumerate(nodes):
        for b in nodes[i + 1:]:
            if frozenset((a, b)) in excluded:
                return f"tells both {a!r} and {b!r}, which exclude each other"
            if (b, a) in order:
                return f"tells {a!r} before {b!r}, against the learned order {b!r} -> {a!r}"
    return ""


def _left_out(told: Sequence[Telling], rare: Mapping[str, int],
              order: frozenset[tuple[str, str]], excluded: set[frozenset[str]]) -> int | None:
    """The index of the one telling of a story the graph does not allow whose leaving out
    makes the rest allowed, the one against most of the order and exclusions first, then one
    of an event the story tells again (leaving it out loses no step the story tells: "Bank
    was not open yet, so I waited outside." read as leaving the bank, before the withdrawal
    and the leaving told after it), then the later; None when no one telling does. Rare
    nodes constrain nothing and are never left out."""
    nodes = [t.node for t in told]
    told_again = Counter(t.event for t in told)
    against = Counter()
    for i, a in enumerate(nodes):
        for j in range(i + 1, len(nodes)):
            b = nodes[j]
            if (b, a) in order or frozenset((a, b)) in excluded:
                against[i] += 1
                against[j] += 1
    for k in sorted(against, key=lambda k: (-against[k], told_again[told[k].event] < 2, -k)):
        rest = [n for i, n in enumerate(nodes) if i != k and n not in rare]
        if nodes[k] not in rare and rest and not _story_verdict(rest, order, excluded):
            return k
    return None


def learn_plot_graph(clustering: EventClustering,
                     config: OrderingConfig | None = None) -> LearnedPlotGraph:
    """The plot graph of a clustering's stories and the clean corpus it allows (see
    :mod:`agents.story_learning.learned_graph` for the nodes and what a story must respect)."""
    config = config or OrderingConfig()
    tellings = tellings_of(clustering)
    told_in = Counter(node for told in tellings.values() for node in {t.node for t in told})
    rare = {node: n for node, n in told_in.items() if n < config.min_node_stories}
    # Rare nodes are too rarely told to learn an order or an exclusion from: they are left
    # out of what is learned and checked, and stay in their stories (unconstrained nodes).
    sequences = {story: tuple(t.node for t in told if t.node not in rare)
                 for story, told in tellings.items()}
    links = learn_precedence(sequences, config)
    evidence = precedence_links(sequences)
    exclusions = learn_exclusions(sequences, config)
    optional, conditional = learn_optional(links, exclusions)
    order = closure(links)

    nodes = graph_nodes(tellings)
    excluded = {ex.events for ex in exclusions}
    kept, dropped, left_out = [], [], []
    for story, told in tellings.items():
        reason = _story_verdict(sequences[story], order, excluded)
        out = _left_out(told, rare, order, excluded) if reason else None
        if out is not None:
            left_out.append(LeftOut(story, told[out].node, told[out].text, reason))
            told = told[:out] + told[out + 1:]
        if reason and out is None:
            dropped.append(DroppedStory(story, reason))
        else:
            kept.append(KeptStory(story, tuple(t.node for t in told),
                                  tuple(t.text for t in told)))
    return LearnedPlotGraph(
        clustering=clustering, config=config, nodes=nodes, links=links,
        precedence=transitive_reduction(links), order=order,
        evidence={pair: evidence[pair] for pair in links}, exclusions=exclusions,
        optional=optional, conditional=conditional, kept=tuple(kept), dropped=tuple(dropped),
        left_out=tuple(left_out), rare=dict(sorted(rare.items(), key=lambda kv: (-kv[1], kv[0]))))
