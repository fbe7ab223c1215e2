"""How far along a project's long step is (an upload or edit being learnt), for the pages:
the stage being made and the fraction of the derivation's stages done so far.

The derivation (:class:`~study_server.workbench.learning.StageCache`) tells each stage it
begins to make; the stages a step finds made are skipped, so an edit that re-learns little
goes from its first stage made to done. Training has its own progress (the job's).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["STAGES", "WorkProgress"]

STAGES = {"read": "reading the stories", "cluster": "grouping the sentences into events",
          "edit": "applying the edits", "order": "ordering the events (the plot graph)",
          "propose": "matching events to actions", "behaviour": "solving the agent",
          "serial": "preparing the page", "draw": "drawing the plot graph"}
"""The derivation's stages in the order a step makes them, with what each does."""


class WorkProgress:
    """Each project's latest step: what it does, its stage, the fraction done."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._steps: dict[int, dict[str, Any]] = {}
        self._current = threading.local()

    @contextmanager
    def working(self, project: int, what: str) -> Iterator[None]:
        """A step of ``project`` (``what``: its name) runs in this thread."""
        step = {"what": what, "running": True, "stage": None, "label": "starting",
                "fraction": 0.0, "stages": [], "started": time.time(), "seconds": 0.0}
        with self._lock:
            self._steps[project] = step
        self._current.project = project
        try:
            yield
        finally:
            self._current.project = None
            with self._lock:
                step.update(running=False, stage=None, label="done", fraction=1.0,
                            seconds=round(time.time() - step["started"], 3))

    def stage(self, name: str) -> None:
        """This thread's step begins stage ``name`` (a stage outside a step is ignored)."""
        project = getattr(self._current, "project", None)
        if project is None:
            return
        order = list(STAGES)
        with self._lock:
            step = self._steps[project]
            step["stages"].append(name)
            step.update(stage=name, label=STAGES.get(name, name),
                        fraction=order.index(name) / len(order) if name in order else
                        step["fraction"])

    def of(self, project: int) -> dict[str, Any]:
        """``project``'s latest step (``{"running": False}`` before the first)."""
        with self._lock:
            step = self._steps.get(project)
            if step is None:
                return {"running": False, "what": None, "stage": None, "fraction": 0.0,
                        "stages": []}
            return {**step, "stages": list(step["stages"]),
                    "seconds": step["seconds"] if not step["running"]
                    else round(time.time() - step["started"], 3)}
