"""The workbench's actions, one method each, shared by the pages and ``quixote workbench``.

A :class:`WorkbenchService` holds the database (projects, versions, jobs, published
agents), the derivation with its stage cache, the folder where trained agents are written,
the study design agents are published into, and (in the server) the training worker.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sqlalchemy import Engine

from study_server.design import StudyDesign
from study_server.serving.long_lived import freeze_long_lived
from study_server.workbench.event_edits import EditError
from study_server.workbench.learning import Learned, StoryError, Workbench, pipeline_modules
from study_server.workbench.mapping_choice import action_options
from study_server.workbench.progress import WorkProgress
from study_server.workbench.project import MAX_STORY_BYTES
from study_server.workbench.publish import publish, published
from study_server.workbench.store import WorkbenchStore
from study_server.workbench.training import (
    TrainingWorker,
    create_job,
    job,
    jobs,
    run_training,
)
from study_server.workbench.worlds import DEFAULT_WORLD, shipped_worlds

__all__ = ["UPLOAD_LIMIT_BYTES", "WorkbenchService", "decode_upload"]

UPLOAD_LIMIT_BYTES = MAX_STORY_BYTES
"""Largest story file (or pasted text) accepted, in bytes."""


def decode_upload(data: bytes, source: str) -> str:
    """A story file's text; a file that is not UTF-8 text is refused at its byte offset."""
    if len(data) > UPLOAD_LIMIT_BYTES:
        raise StoryError(f"{source}: {len(data)} bytes is too large; expected at most "
                         f"{UPLOAD_LIMIT_BYTES} bytes", None)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise StoryError(f"{source}: not UTF-8 text (byte offset {error.start}); expected "
                         "stories as text: plain, numbered, JSONL or a clean corpus",
                         None) from None
    if "\x00" in text:
        raise StoryError(f"{source}: a binary file (NUL byte at offset "
                         f"{text.index(chr(0))}); expected stories as text", None)
    return text.removeprefix("\ufeff")


def _sentences(learned: Learned) -> dict[str, Any]:
    """The stories, events (sentences grouped by identical text) and discarded sentences."""
    def groups(sentences) -> list[dict[str, Any]]:
        by_text: dict[str, dict[str, Any]] = {}
        for s in sentences:
            group = by_text.setdefault(s.text, {"text": s.text, "ids": [], "stories": []})
            group["ids"].append(s.id)
            group["stories"].append(s.story)
        return list(by_text.values())

    return {
        "stories": [{"id": s.id, "sentences": [{"id": x.id, "text": x.text}
                                               for x in s.sentences]}
                    for s in learned.corpus.stories],
        "events": [{"name": e.name, "size": len(e.sentences),
                    "stories": sorted({s.story for s in e.sentences}),
                    "sentences": groups(e.sentences)}
                   for e in learned.clustering.events],
        "discarded": [{"id": d.sentence.id, "story": d.sentence.story,
                       "text": d.sentence.text, "reason": d.reason}
                      for d in learned.clustering.discarded],
    }


def _by_margin(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The mapping's rows, the least sure grounding first (rows without a margin keep their
    order, after)."""
    return sorted(rows, key=lambda r: (r["margin"] is None, r["margin"] or 0.0))


class WorkbenchService:
    """Every workbench action on one database."""

    def __init__(self, engine: Engine, folder: str | Path, design: StudyDesign,
                 database_url: str | None = None, background: bool = False) -> None:
        self.engine = engine
        self.folder = Path(folder)
        self.design = design
        self.database_url = database_url or engine.url.render_as_string(hide_password=False)
        self.store = WorkbenchStore(engine, Workbench())
        self.progress = WorkProgress()
        """How far along each project's upload or edit is (the pages poll it)."""
        self.store.workbench.cache.observer = self.progress.stage
        self.worker = TrainingWorker(self.database_url, self.folder / "agents") \
            if background else None
        self.warming: threading.Thread | None = None
        """The warm-up's thread, once :meth:`start_warm_up` started it."""
        self._warm_up_lock = threading.Lock()

    def warm_up(self, projects: int = 4,
                also: Callable[[], object] | None = None) -> dict[str, float]:
        """Make now what the first edit would otherwise wait for: the derivation's resources
        (parser, vectors, the judging scenario, the compiled solver, the drawing), then every
        stage of the latest version of the ``projects`` newest projects (their sentences
        parsed and clustered, the graph drawn, the agent solved), then ``also`` (the server
        compiles its pages); seconds per part.

        What it loaded lives as long as the process, so it is then moved out of the
        garbage collector's sight (:func:`~study_server.serving.long_lived.freeze_long_lived`): a full collection would otherwise walk
        the half-million objects of the models and word vectors, a pause of 0.2-0.8 s in
        whatever request it fell on.
        """
        seconds = self.store.workbench.resources.warm_up()
        began = time.perf_counter()
        for info in self.store.projects()[:projects]:
            self.overview(info["id"], replays=True)
            self.graph_svg(info["id"])
        seconds["projects"] = time.perf_counter() - began
        if also is not None:
            began = time.perf_counter()
            also()
            seconds["also"] = time.perf_counter() - began
        freeze_long_lived()
        return seconds

    def start_warm_up(self, also: Callable[[], object] | None = None) -> threading.Thread:
        """:meth:`warm_up` in a daemon thread, started once (the same thread after that;
        join it to wait)."""
        with self._warm_up_lock:
            if self.warming is None:
                self.warming = threading.Thread(target=self.warm_up, kwargs={"also": also},
                                                name="workbench-warm-up", daemon=True)
                self.warming.start()
            return self.warming

    # -- reading ----------------------------------------------------------------------------
    def learned(self, state: dict[str, Any]) -> tuple[Learned | None, str]:
        """The derivation of ``state``, or None and why not."""
        if not state.get("stories"):
            return None, "no stories yet: upload a file or paste them"
        try:
            return self.store.workbench.learn(state), ""
        except StoryError as error:
            return None, str(error)

    def overview(self, project: int | str, number: int | None = None,
                 replays: bool = False) -> dict[str, Any]:
        """Everything a page shows of one project version, as JSON-ready data."""
        info = self.store.project(project)
        version = self.store.version(info["id"], number)
        state = version["state"]
        learned, why = self.learned(state)
        started = time.perf_counter()
        world = self.store.workbench.world(state)
        out: dict[str, Any] = {
            "project": info, "version": version["number"], "head": info["head"],
            "world": {"file": world.name, "name": world.title,
                      "hand_made": world.is_pharmacy},
            "stories_source": state["stories"] and {k: state["stories"][k]
                                                    for k in ("source", "format")},
            "pipeline": pipeline_modules(), "problem": why, "learned": None,
        }
        if learned is None:
            return out
        behaviour = self.store.workbench.behaviour(learned)
        out["seconds"] = round(time.perf_counter() - started, 4)
        warnings = learned.stealing_warnings()
        graph = learned.graph
        out["learned"] = {
            **self.store.workbench.cache.get("serial", learned.keys["edit"],
                                             lambda: _sentences(learned)),
            "edit_errors": [{"edit": i + 1, "error": e} for i, e in learned.edit_errors],
            "thresholds": learned.thresholds,
            "clean_stories": len(learned.clean_sequences),
            "tree_nodes": learned.full_tree.n_nodes,
            "graph_note": learned.graph_note,
            "has_graph": learned.graph is not None and pipeline_modules()["drawing"],
            "mapping": _by_margin([
                {"event": e.name, "proposals": learned.proposals.get(e.name, []),
                 "choice": learned.choices.get(e.name, []),
                 "chosen_by": learned.chosen_by.get(e.name),
                 "removed": e.name in learned.removed_events,
                 "margin": learned.margins.get(e.name, (None, ""))[0],
                 "runner_up": learned.margins.get(e.name, (None, ""))[1],
                 "warning": warnings.get(e.name, "")}
                for e in learned.clustering.events]),
            "warnings": learned.warnings,
            "dropped": [{"story": d.story, "reason": d.reason}
                        for d in getattr(graph, "dropped", ())],
            "left_out": [{"story": o.story, "event": o.node, "text": o.text,
                          "reason": o.reason} for o in getattr(graph, "left_out", ())],
            "joined": [j.story for j in getattr(graph, "joined", ())],
            "removed_events": learned.removed_events,
            "agent": [b.to_dict(view=replays) for b in behaviour],
        }
        return out

    def graph_svg(self, project: int | str, number: int | None = None) -> str | None:
        """The plot graph's picture (None when the ordering stage is not installed)."""
        info = self.store.project(project)
        learned, _ = self.learned(self.store.version(info["id"], number)["state"])
        return None if learned is None else self.store.workbench.graph_svg(learned)

    def options(self, project: int | str) -> list[str]:
        """The labels an event of the project's world may map to."""
        info = self.store.project(project)
        return action_options(self.store.workbench.world(self.store.version(info["id"],
                                                                            1)["state"]))

    @staticmethod
    def worlds() -> dict[str, str]:
        """The shipped world files a project may be made in: file name -> world's name."""
        return shipped_worlds()

    # -- changing ---------------------------------------------------------------------------
    def create(self, name: Any, world: Any = None) -> dict[str, Any]:
        """A new project of the shipped world file ``world`` (default: Pharmacy World)."""
        return self.store.create_project(name, world or DEFAULT_WORLD)

    def edit(self, project: int | str, base: Any, edit: Any) -> dict[str, Any]:
        """Apply an edit made on version ``base`` (see :meth:`WorkbenchStore.edit`)."""
        info = self.store.project(project)
        what = "upload" if isinstance(edit, dict) and edit.get("op") == "stories" else "edit"
        with self.progress.working(info["id"], what):
            return self.store.edit(info["id"], base, edit)

    def upload(self, project: int | str, base: Any, data: bytes, fmt: str,
               source: str) -> dict[str, Any]:
        """New stories from a file's bytes."""
        text = decode_upload(data, source)
        return self.edit(project, base, {"op": "stories", "text": text, "format": fmt,
                                         "source": source})

    def train(self, project: int | str, number: int | None = None, episodes: Any = 200_000,
              seed: Any = 0, options: Any = ()) -> dict[str, Any]:
        """Queue (server) or run (command line) the training of a project version;
        ``options``: Q-learning's options to turn on (``training.RULE_OPTIONS``)."""
        info = self.store.project(project)
        version = self.store.version(info["id"], number)
        learned, why = self.learned(version["state"])
        if learned is None:
            raise EditError(f"nothing to train: {why}")
        job_id = create_job(self.engine, info["id"], version["number"], episodes, seed,
                            options)
        if self.worker is not None:
            self.worker.submit(job_id)
        else:
            run_training(self.database_url, job_id, self.folder / "agents",
                         self.store.workbench)
        return job(self.engine, job_id)

    def job(self, job_id: str) -> dict[str, Any]:
        """One training job."""
        return job(self.engine, job_id)

    def jobs(self, project: int | str) -> list[dict[str, Any]]:
        """A project's training jobs."""
        return jobs(self.engine, self.store.project(project)["id"])

    def publish(self, job_id: str, name: Any) -> dict[str, Any]:
        """Publish a trained agent and write the design that adds it."""
        return publish(self.engine, job_id, name, self.design, self.folder / "designs")

    def published(self) -> list[dict[str, Any]]:
        """Every published agent, with the design file that adds it."""
        rows = published(self.engine)
        for row in rows:
            row["design_path"] = str(self.folder / "designs" / f"{row['name']}.toml")
        return rows
