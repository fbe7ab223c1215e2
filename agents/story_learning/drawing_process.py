"""The plot graph's pictures drawn in a process of its own, while this one goes on.

Drawing a hundred events takes matplotlib about a second, and saving each format a little
more, after about half a second of imports. Started with the command, :class:`DrawingProcess`
imports matplotlib in a child while this process parses; once the plot graph is learned, the
child draws it once and saves every format while this process matches the events onto
actions and checks the agent, so this process never imports matplotlib. (The PNG in a child
and the SVG here took this process's core for a second and a half of imports and drawing, on
a machine of two cores; a child for each format, a second of processor time more at the
start.) The pictures are those of :func:`~agents.story_learning.drawing.draw_plot_graph_formats`,
byte for byte.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from agents.story_learning.drawing import FORMATS, GraphOutline, draw_outline
from agents.story_learning.learned_graph import LearnedPlotGraph
from agents.story_learning.worker_process import ClosedOnExit, WorkerProcess

__all__ = ["DrawingProcess", "PendingPictures"]


@dataclass(frozen=True)
class PendingPictures:
    """Pictures being drawn in a child process."""

    formats: tuple[str, ...]
    wait: Callable[[], dict[str, bytes]]
    """Waits for them the first time: format -> bytes (the same afterwards)."""


class DrawingProcess(ClosedOnExit):
    """:func:`~agents.story_learning.drawing.draw_outline` of every format of ``formats`` in
    one child process (a :class:`~agents.story_learning.worker_process.WorkerProcess`),
    started (and importing matplotlib) at construction. ``close`` ends it (also a context
    manager)."""

    def __init__(self, formats: Sequence[str] = FORMATS) -> None:
        for fmt in formats:
            if fmt not in FORMATS:
                raise ValueError(f"picture format {fmt!r}; expected 'png' or 'svg'")
        self.formats = tuple(formats)
        self._worker = WorkerProcess(_import_matplotlib, "the plot graph's drawing")

    def submit(self, graph: LearnedPlotGraph) -> PendingPictures:
        """Send ``graph``'s outline to the child now; return its pictures, pending."""
        pending = self._worker.submit(draw_outline, GraphOutline.of(graph), self.formats)
        return PendingPictures(self.formats, pending)

    def close(self) -> None:
        self._worker.close()


def _import_matplotlib() -> None:
    """The child's start: what drawing imports, loaded before the first graph comes."""
    import matplotlib.figure  # noqa: F401 -- now, while the parent parses
    import matplotlib.patches  # noqa: F401
