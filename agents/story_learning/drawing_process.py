"""The plot graph's pictures drawn in a process of their own, while this one goes on.

Drawing a hundred events takes matplotlib about a second for the PNG alone, after about half
a second of imports. Started with the command, :class:`DrawingProcess` imports matplotlib
while this process parses; once the plot graph is learned, it draws the PNG while this
process matches the events onto actions, checks the agent and draws the SVG. The pictures are
those of :func:`~agents.story_learning.drawing.draw_plot_graph_formats`, byte for byte.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from agents.story_learning.drawing import FORMATS, GraphOutline, draw_outline
from agents.story_learning.learned_graph import LearnedPlotGraph
from agents.story_learning.worker_process import WorkerProcess, serve

__all__ = ["DrawingProcess", "main"]


class DrawingProcess:
    """:func:`~agents.story_learning.drawing.draw_outline` in a child process (:func:`main`
    of this module), started (and importing matplotlib) at construction. ``close`` ends it
    (also a context manager)."""

    def __init__(self) -> None:
        self._worker = WorkerProcess(__name__, "the plot graph's drawing")

    def submit(self, graph: LearnedPlotGraph, formats: Sequence[str] = FORMATS
               ) -> Callable[[], dict[str, bytes]]:
        """Send ``graph``'s outline now; return the function that waits for its pictures
        (format -> bytes). One graph at a time."""
        return self._worker.submit((GraphOutline.of(graph), tuple(formats)))

    def close(self) -> None:
        self._worker.close()

    def __enter__(self) -> DrawingProcess:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()


def main() -> None:
    """The child: import matplotlib, then draw each (outline, formats) sent."""
    serve(_drawer)


def _drawer() -> Callable[[tuple], dict[str, bytes]]:
    import matplotlib.figure  # noqa: F401 -- now, while the parent parses
    import matplotlib.patches  # noqa: F401

    return lambda request: draw_outline(*request)
