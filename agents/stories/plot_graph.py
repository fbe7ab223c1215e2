"""The plot graph: scenes, their constraints, and how many storytellers told each ordering.

The file format is documented in ``agents/data/plot_graph.toml`` itself. A *legal ordering*
is a sequence of distinct scenes that contains every required scene, at most one of each
exclusive group, exactly one of each ``exactly_one`` group, only scenes whose conditions
hold, and respects every precedence whenever both scenes occur. Precedence is transitive:
``a`` before ``b`` and ``b`` before ``c`` put ``a`` before ``c`` even in an ordering without
``b``.

Every legal ordering must have a ``[[tellings]]`` entry, unless the file says
``untold_orderings = "allowed"`` (a top-level key, default ``"refused"``): a plot graph learned
from written stories (``quixote stories learn``) allows more orderings than its storytellers
told, and its tellings are the told ones only.
"""

from __future__ import annotations

import itertools
import tomllib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from agents.text_files import read_text
from agents.toml_lines import key_lines
from agents.toml_schema import field_name, refusal_text

__all__ = ["PlotGraph", "ToldOrdering", "default_plot_graph_path", "load_plot_graph",
           "reachability", "transitive_closure"]


@dataclass(frozen=True)
class ToldOrdering:
    """One ordering of scenes and how many storytellers told it (a ``[[tellings]]`` table of
    the file; one telling of an event in one story is
    :class:`agents.story_learning.learned_graph.Telling`)."""

    order: tuple[str, ...]
    storytellers: int


@dataclass(frozen=True)
class PlotGraph:
    """A parsed plot graph."""

    scenes: dict[str, tuple[tuple[str, str], ...]]
    """Scene name -> its (event, sentence) pairs in order."""
    required: frozenset[str]
    exclusive: tuple[frozenset[str], ...]
    exactly_one: tuple[frozenset[str], ...]
    conditions: tuple[tuple[str, str, frozenset[str]], ...]
    """(scene, "all" | "any", scenes)."""
    precedence: frozenset[tuple[str, str]]
    """(before, after) pairs."""
    optional_events: frozenset[str]
    skip_share: float
    fully_told_share: float
    seed: int
    tellings: tuple[ToldOrdering, ...]
    """The orderings told, each with its storytellers (the file's ``[[tellings]]``)."""
    untold_orderings: str = "refused"
    """``refused``: every legal ordering must be told; ``allowed``: only told ones are."""

    def precedence_closure(self) -> frozenset[tuple[str, str]]:
        """Every (before, after) pair that precedence implies, through chains too."""
        return transitive_closure(self.precedence)

    def is_legal(self, order: tuple[str, ...]) -> bool:
        """Whether ``order`` is a legal ordering of scenes."""
        return self._is_legal(order, self.precedence_closure())

    def _is_legal(self, order: tuple[str, ...], closure: frozenset[tuple[str, str]]) -> bool:
        present = set(order)
        if len(present) != len(order) or not self.required <= present:
            return False
        if any(len(group & present) > 1 for group in self.exclusive):
            return False
        if any(len(group & present) != 1 for group in self.exactly_one):
            return False
        for scene, kind, needed in self.conditions:
            if scene in present:
                hold = needed <= present if kind == "all" else bool(needed & present)
                if not hold:
                    return False
        position = {scene: i for i, scene in enumerate(order)}
        return all(
            position[b] < position[a]
            for b, a in closure
            if b in position and a in position
        )

    def legal_orderings(self) -> list[tuple[str, ...]]:
        """Every legal ordering, sorted (brute force: the graph has a handful of scenes)."""
        names = sorted(self.scenes)
        closure = self.precedence_closure()
        found = []
        for size in range(1, len(names) + 1):
            for subset in itertools.combinations(names, size):
                for order in itertools.permutations(subset):
                    if self._is_legal(order, closure):
                        found.append(order)
        return sorted(found)

    def events_of(self, order: tuple[str, ...]) -> list[tuple[str, str]]:
        """The (event, sentence) pairs of a fully told ordering."""
        return [pair for scene in order for pair in self.scenes[scene]]


def reachability(edges: Iterable[tuple[str, str]],
                 names: Sequence[str] | None = None) -> tuple[list[str], np.ndarray]:
    """The nodes (``names``, default: those of ``edges``, sorted) and the boolean matrix
    ``reach[i, j]``: there is a path from node i to node j along ``edges`` (``reach[i, i]``
    only around a cycle). scipy's :func:`~scipy.sparse.csgraph.shortest_path`, a
    breadth-first search from every node in compiled code: the story learner asks for it
    once per link it breaks, on graphs of hundreds of events (300 events: 0.7 to 7 ms)."""
    # scipy.sparse takes 0.2 s to import, and most readers of plot graphs never ask this
    from scipy.sparse import csgraph

    edges = list(edges)
    names = sorted({n for edge in edges for n in edge}) if names is None else list(names)
    index = {name: i for i, name in enumerate(names)}
    size = len(names)
    adjacency = np.zeros((size, size), dtype=bool)
    if edges:
        adjacency[[index[a] for a, _ in edges], [index[b] for _, b in edges]] = True
    reach = np.isfinite(csgraph.shortest_path(adjacency, unweighted=True))
    np.fill_diagonal(reach, False)  # its distance 0 is no path: a node reaches itself
    reach[np.diag_indices(size)] = (adjacency.diagonal()  # by a loop of one link
                                    | (adjacency & reach.T).any(axis=1))  # or of more
    return names, reach


def transitive_closure(edges: Iterable[tuple[str, str]]) -> frozenset[tuple[str, str]]:
    """Every (a, b) with a path from a to b along ``edges``."""
    names, reach = reachability(edges)
    rows, cols = np.nonzero(reach)
    return frozenset((names[i], names[j]) for i, j in zip(rows.tolist(), cols.tolist(),
                                                          strict=True))


def default_plot_graph_path() -> Path:
    """The plot graph of the paper's case study, shipped with the package."""
    return Path(str(resources.files("agents") / "data" / "plot_graph.toml"))


def _names(value, key: Sequence[str | int], scenes, refused) -> frozenset[str]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise refused(key, f"must be a list of scene names, got {value!r}")
    unknown = [v for v in value if v not in scenes]
    if unknown:
        raise refused(key, f"names unknown scene(s) {unknown}; known scenes are "
                           f"{sorted(scenes)}")
    return frozenset(value)


def load_plot_graph(path: str | Path | None = None, check_tellings: bool = True) -> PlotGraph:
    """Read and validate a plot graph file; every telling must be a legal ordering.

    ``check_tellings=False`` skips checking the tellings, for readers that need the scenes
    and constraints only.
    """
    path = Path(path) if path is not None else default_plot_graph_path()
    text = read_text(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: not valid TOML: {error}") from None
    lines = key_lines(text)

    def refused(key: Sequence[str | int], message: str) -> ValueError:
        """``FILE: line N: FIELD: message``, as every config file of the project says it."""
        return ValueError(refusal_text(str(path), lines.line(key), field_name(key), message))

    scenes = {}
    for name, scene in data.get("scenes", {}).items():
        events = scene.get("events")
        if (not isinstance(events, list) or not events
                or not all(isinstance(e, list) and len(e) == 2 for e in events)):
            raise refused(["scenes", name, "events"], "must be a non-empty list of "
                          f"[event, sentence] pairs, got {events!r}")
        scenes[name] = tuple((str(e), str(s)) for e, s in events)
    if not scenes:
        raise refused(["scenes"], "the plot graph has no [scenes.*] tables")
    c = data.get("constraints", {})
    at = ["constraints"]
    precedence = set()
    for n, rule in enumerate(c.get("precedence", [])):
        before = _names([rule.get("before")], [*at, "precedence", n, "before"], scenes, refused)
        for after in _names(rule.get("after", []), [*at, "precedence", n, "after"], scenes,
                            refused):
            precedence.add((next(iter(before)), after))
    conditions = []
    for n, rule in enumerate(c.get("conditions", [])):
        kind = "all" if "all" in rule else "any"
        scene = rule.get("scene")
        _names([scene], [*at, "conditions", n, "scene"], scenes, refused)
        conditions.append((scene, kind, _names(rule.get(kind), [*at, "conditions", n, kind],
                                               scenes, refused)))
    optional = data.get("optional", {})
    untold = data.get("untold_orderings", "refused")
    if untold not in ("refused", "allowed"):
        raise refused(["untold_orderings"], f"{untold!r}; expected 'refused' or 'allowed'")
    graph = PlotGraph(
        scenes=scenes,
        required=_names(c.get("required", []), [*at, "required"], scenes, refused),
        exclusive=tuple(_names(g, [*at, "exclusive", n], scenes, refused)
                        for n, g in enumerate(c.get("exclusive", []))),
        exactly_one=tuple(_names(g, [*at, "exactly_one", n], scenes, refused)
                          for n, g in enumerate(c.get("exactly_one", []))),
        conditions=tuple(conditions),
        precedence=frozenset(precedence),
        optional_events=frozenset(optional.get("events", [])),
        skip_share=float(optional.get("skip_share", 0.0)),
        fully_told_share=float(optional.get("fully_told_share", 1.0)),
        seed=int(optional.get("seed", 0)),
        tellings=tuple(
            ToldOrdering(tuple(t.get("order", [])), int(t.get("storytellers", 0)))
            for t in data.get("tellings", [])
        ),
        untold_orderings=untold,
    )
    if not 0.0 <= graph.skip_share <= 1.0 - graph.fully_told_share <= 1.0:
        raise refused(["optional", "skip_share"],
                      f"{graph.skip_share} must lie between 0 and 1 - fully_told_share "
                      f"({1.0 - graph.fully_told_share})")
    if not check_tellings:
        return graph
    told = {}
    for number, telling in enumerate(graph.tellings, start=1):
        key = ["tellings", number - 1]
        if not graph.is_legal(telling.order):
            raise refused([*key, "order"], f"tellings #{number} {list(telling.order)} is not a "
                          "legal ordering of the plot graph")
        if telling.order in told:
            raise refused([*key, "order"],
                          f"tellings #{number} repeats tellings #{told[telling.order]}")
        if telling.storytellers < 1:
            raise refused([*key, "storytellers"], f"tellings #{number} has storytellers = "
                          f"{telling.storytellers}; expected a positive count")
        told[telling.order] = number
    if graph.untold_orderings == "allowed":
        if not told:
            raise refused(["tellings"], "the plot graph has no [[tellings]]")
        return graph
    untold = sorted(set(graph.legal_orderings()) - set(told))
    if untold:
        raise refused(["tellings"], "legal ordering(s) with no tellings entry: "
                      f"{[list(o) for o in untold]}")
    return graph
