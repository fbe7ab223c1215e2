"""Conceptual locality: which story events start a new errand while another is unfinished.

People finish one errand before they start the next (paper, section 7: Quixote goes to the
bank between two examinations, people do not). The locality agent is taught that habit by
one reward term (stated in :mod:`agents.reward`); this module decides where it applies, from
data only:

- **Errands** group the plot graph's scenes that serve one purpose. They are the
  ``[errands]`` table of the plot graph file (``name = [scene, ...]``); without that table,
  the scenes linked by mutual exclusions (``exclusive`` and ``exactly_one`` groups: the
  alternative ways of doing one thing) form one errand. A scene in no errand is an errand
  of its own. An event belongs to the errands of every scene that tells it; an event no
  scene tells belongs to none and never counts.
- At a tree node, an errand is **unfinished** when it has started (an event of it lies on
  the path from the root) and the stories below the node still tell one of its events
  that storytellers do not skip (the plot graph's optional events, such as "Leave Clinic",
  do not keep an errand open: the world makes the agent leave a building anyway).
- Advancing to a node **interrupts** when its event starts a new errand (it belongs neither
  to the errand of the parent's event nor to an errand unfinished at the parent) while
  some other errand is unfinished at the parent.

Both depend on the tree node alone, so no state is added to the product MDP.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from agents.stories.plot_graph import PlotGraph, default_plot_graph_path, load_plot_graph
from agents.text_files import read_text
from agents.tree import TrajectoryTree

__all__ = ["Errands", "event_errands", "interrupting_nodes", "load_errands",
           "unfinished_errands"]


@dataclass(frozen=True)
class Errands:
    """The errands of each story event, read from a plot graph."""

    of_event: dict[str, frozenset[str]]
    """Event -> the errands it belongs to (none for an event no scene tells)."""
    optional: frozenset[str] = frozenset()
    """Events storytellers may skip: they never keep an errand unfinished."""

    def of(self, event: str | None) -> frozenset[str]:
        """The errands of ``event`` (none for the root or an unknown event)."""
        return self.of_event.get(event, frozenset()) if event is not None else frozenset()


def load_errands(path: str | Path | None = None) -> Errands:
    """The errands of a plot graph file (default: the shipped one)."""
    path = Path(path) if path is not None else default_plot_graph_path()
    graph = load_plot_graph(path, check_tellings=False)
    table = tomllib.loads(read_text(path)).get("errands")
    if table is None:
        return event_errands(graph, _linked_scenes(graph))
    if not isinstance(table, dict):
        raise ValueError(f"{path}: [errands] must be a table of name = [scene, ...], "
                         f"got {table!r}")
    groups = {}
    for name, scenes in table.items():
        if not (isinstance(scenes, list) and scenes
                and all(isinstance(s, str) and s in graph.scenes for s in scenes)):
            raise ValueError(f"{path}: errands.{name} = {scenes!r}; expected a non-empty list "
                             f"of scenes from {sorted(graph.scenes)}")
        groups[name] = tuple(scenes)
    return event_errands(graph, groups)


def event_errands(graph: PlotGraph, errands: dict[str, tuple[str, ...]]) -> Errands:
    """The errands of each event, from errands given as scenes (a scene in none is its own)."""
    of_scene: dict[str, set[str]] = {scene: set() for scene in graph.scenes}
    for name, scenes in errands.items():
        for scene in scenes:
            of_scene[scene].add(name)
    result: dict[str, set[str]] = {}
    for scene, names in of_scene.items():
        for event, _ in graph.scenes[scene]:
            result.setdefault(event, set()).update(names or {scene})
    return Errands({event: frozenset(names) for event, names in result.items()},
                   graph.optional_events)


def _linked_scenes(graph: PlotGraph) -> dict[str, tuple[str, ...]]:
    """The connected groups of scenes under the graph's mutual exclusions."""
    group = {scene: scene for scene in graph.scenes}

    def root(scene: str) -> str:
        while group[scene] != scene:
            scene = group[scene]
        return scene

    for linked in (*graph.exclusive, *graph.exactly_one):
        first, *rest = sorted(linked)
        for scene in rest:
            group[root(scene)] = root(first)
    errands: dict[str, list[str]] = {}
    for scene in sorted(graph.scenes):
        errands.setdefault(root(scene), []).append(scene)
    return {name: tuple(scenes) for name, scenes in errands.items()}


def unfinished_errands(tree: TrajectoryTree, errands: Errands) -> list[frozenset[str]]:
    """For every node, the errands started on its path that the stories below continue
    with an event storytellers do not skip."""
    n = len(tree.events)
    started: list[frozenset[str]] = [frozenset()] * n
    for node in range(1, n):  # parents precede children
        started[node] = started[tree.parents[node]] | errands.of(tree.events[node])
    below: list[frozenset[str]] = [frozenset()] * n
    for node in range(n - 1, 0, -1):
        parent, event = tree.parents[node], tree.events[node]
        told = errands.of(event) if event not in errands.optional else frozenset()
        below[parent] = below[parent] | below[node] | told
    return [started[node] & below[node] for node in range(n)]


def interrupting_nodes(tree: TrajectoryTree, errands: Errands) -> list[bool]:
    """For every node, whether advancing to it starts a new errand while another is unfinished."""
    unfinished = unfinished_errands(tree, errands)
    result = [False] * len(tree.events)
    for node in range(1, len(tree.events)):
        own = errands.of(tree.events[node])
        parent = tree.parents[node]
        going_on = unfinished[parent] | errands.of(tree.events[parent])
        result[node] = bool(own) and bool(unfinished[parent]) and not own & going_on
    return result
