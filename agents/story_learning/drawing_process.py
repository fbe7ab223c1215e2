"""The plot graph's pictures drawn in processes of their own, while this one goes on.

Drawing a hundred events takes matplotlib about a second for the PNG and half a second for
the SVG, after about half a second of imports. Started with the command,
:class:`DrawingProcess` imports matplotlib in one child per format it is given while this
process parses; once the plot graph is learned, they draw while this process matches the
events onto actions and checks the agent. ``stories learn`` draws the PNG so, and the SVG
itself after the mapping: a child for each costs a second of processor time more at the
start, which a machine of two cores pays for. The pictures are those of
:func:`~agents.story_learning.drawing.draw_plot_graph_formats`, byte for byte.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from agents.story_learning.drawing import FORMATS, GraphOutline, draw_outline
from agents.story_learning.learned_graph import LearnedPlotGraph
from agents.story_learning.worker_process import ClosedOnExit, WorkerProcess, serve

__all__ = ["DrawingProcess", "PendingPictures", "main"]


@dataclass(frozen=True)
class PendingPictures:
    """Pictures being drawn in child processes."""

    formats: tuple[str, ...]
    wait: Callable[[], dict[str, bytes]]
    """Waits for them the first time: format -> bytes (the same afterwards)."""


class DrawingProcess(ClosedOnExit):
    """:func:`~agents.story_learning.drawing.draw_outline` in child processes (:func:`main`
    of this module), one per format of ``formats``, started (and importing matplotlib) at
    construction. ``close`` ends them (also a context manager)."""

    def __init__(self, formats: Sequence[str] = FORMATS) -> None:
        self._workers: dict[str, WorkerProcess] = {}
        try:
            for fmt in formats:
                if fmt not in FORMATS:
                    raise ValueError(f"picture format {fmt!r}; expected 'png' or 'svg'")
                self._workers[fmt] = WorkerProcess(__name__, f"the plot graph's {fmt} drawing")
        except BaseException:
            self.close()
            raise

    def submit(self, graph: LearnedPlotGraph) -> PendingPictures:
        """Send ``graph``'s outline to every child now; return its pictures, pending. One
        graph at a time."""
        outline = GraphOutline.of(graph)
        pending = {fmt: worker.submit((outline, (fmt,)))
                   for fmt, worker in self._workers.items()}
        return PendingPictures(tuple(pending), functools.cache(
            lambda: {fmt: wait()[fmt] for fmt, wait in pending.items()}))

    def close(self) -> None:
        for worker in self._workers.values():
            worker.close()


def main() -> None:
    """A child: import matplotlib, then draw each (outline, formats) sent."""
    serve(_drawer)


def _drawer() -> Callable[[tuple], dict[str, bytes]]:
    import matplotlib.figure  # noqa: F401 -- now, while the parent parses
    import matplotlib.patches  # noqa: F401

    return lambda request: draw_outline(*request)
