"""What every derivation of the workbench shares, loaded once per process: the sentence
parser, the sentence encoder, the word vectors, and each world a project names
(:class:`~study_server.workbench.worlds.ProjectWorld`: its tables, its sentences, what its
actions need, its triggers and, for Pharmacy World, the shipped scenario that judges its
agents), made once per world. These are models and tables, nothing derived from a project:
what is derived is cached by :class:`~.learning.Workbench`.

Each is made on first use, under its own lock (a request that needs the scenario does not
wait for the parser). :meth:`WorkbenchResources.warm_up` makes all of them, and runs the
compiled solver and the drawing once, so that the server can do it in the background when it
starts rather than inside the first edit.
"""

from __future__ import annotations

import contextlib
import importlib
import threading
import time
import warnings
from collections.abc import Callable
from importlib import resources
from typing import Any

from study_server.workbench.worlds import DEFAULT_WORLD, ProjectWorld, world_path

__all__ = ["WARM_UP_CORPUS", "WARM_UP_STORIES", "WorkbenchResources", "pipeline_module",
           "pipeline_modules"]

WARM_UP_CORPUS = "pharmacy_world_stories.txt"
"""The shipped free-text corpus (``agents/data``), whose first stories warm the pipeline up."""
WARM_UP_STORIES = 8
"""How many of its stories: enough for every stage to have events to work on."""


def pipeline_module(name: str):
    """The module ``agents.story_learning.<name>``, or None when it is not installed."""
    full = f"agents.story_learning.{name}"
    try:
        return importlib.import_module(full)
    except ModuleNotFoundError as error:
        if error.name in (full, "agents.story_learning"):
            return None
        raise


def pipeline_modules() -> dict[str, bool]:
    """Which stages of the free-text pipeline are installed."""
    return {name: pipeline_module(name) is not None
            for name in ("reading", "clustering", "ordering", "drawing", "action_matching")}


class WorkbenchResources:
    """The parser, encoder, vectors and worlds, each made once.

    Each method imports what it makes when first called (models, word vectors, the compiled
    world: seconds and hundreds of megabytes), so a server whose researchers never open the
    workbench never loads them. ``sentences="none"`` runs without the sentence encoder, as
    ``quixote stories learn --sentences none`` does (and as the workbench does without the
    ``embed`` extra)."""

    _NAMES = ("parser", "vectors", "encoder", "worlds")

    def __init__(self, sentences: str = "minilm") -> None:
        if sentences not in ("minilm", "none"):
            raise ValueError(f"sentence encoder {sentences!r}; expected minilm or none")
        self.sentences = sentences
        self._made: dict[str, Any] = {}
        self._locks = {name: threading.Lock() for name in self._NAMES}
        self._worlds: dict[str, ProjectWorld] = {}
        self._missing: dict[str, str] = {}

    def _once(self, name: str, make: Callable[[], Any]) -> Any:
        with self._locks[name]:
            if name not in self._made:
                self._made[name] = make()
            return self._made[name]

    def parser(self):
        """The clustering's sentence parser (spaCy when installed, else the lexical
        fallback: :func:`agents.story_learning.parsing.load_parser`), loaded once."""
        return self._once("parser", lambda: pipeline_module("parsing").load_parser())

    def vectors(self):
        """The matcher's word vectors, one table a process: GloVe, the pipeline's default,
        or without its extra the lexical fallback, with a warning (as ``quixote stories
        learn`` does)."""
        # made when first asked (the class's doc): not at the server's start
        from agents.word_vectors import GLOVE_MISSING, installed_vectors, vectors_by_name

        def load():
            name = installed_vectors()
            if name == "lexical":
                warnings.warn(GLOVE_MISSING, stacklevel=2)
                self._missing["vectors"] = GLOVE_MISSING
            return vectors_by_name(name)

        return self._once("vectors", load)

    def encoder(self):
        """The sentence encoder of the clustering and the grounding (all-MiniLM-L6-v2, the
        ``embed`` extra), loaded once; None without the extra (or with ``sentences="none"``),
        with the warning ``quixote stories learn`` gives."""
        # made when first asked (the class's doc): not at the server's start
        from agents.story_learning.remembered_vectors import KeptVectors
        from agents.story_learning.sentence_vectors import (
            SentenceEncoder,
            without_encoder_warning,
        )

        def load():
            if self.sentences == "none":
                return None
            encoder = SentenceEncoder()
            try:
                encoder.model  # noqa: B018 -- load now, so a missing extra is known here
            except ValueError as error:
                self._missing["encoder"] = without_encoder_warning(error)
                warnings.warn(self._missing["encoder"], stacklevel=2)
                return None
            return KeptVectors(encoder)  # every learn of every project reuses its vectors

        return self._once("encoder", load)

    def notices(self, grounded: bool) -> list[str]:
        """What is missing and what runs instead, in the words of ``quixote stories learn``:
        the encoder (when its extra is missing), and GloVe when the word-vector matcher runs
        without it (``grounded`` False)."""
        out = [self._missing["encoder"]] if "encoder" in self._missing else []
        if not grounded:
            with contextlib.suppress(ValueError):
                self.vectors()
            if "vectors" in self._missing:
                out.append(self._missing["vectors"])
        return out

    def world(self, name: str = DEFAULT_WORLD) -> ProjectWorld:
        """The shipped world file ``name`` (``restaurant.toml``), made once a process."""
        world_path(name)  # an unknown name is refused before anything is made
        with self._locks["worlds"]:
            if name not in self._worlds:
                self._worlds[name] = ProjectWorld(name)
            return self._worlds[name]

    def judge(self):
        """The shipped scenario: its world, full tree and hand-made mapping judge every
        Pharmacy World agent (its tables are built here, not at import)."""
        return self.world().judge

    def world_triggers(self):
        """:func:`agents.product.world_triggers` of Pharmacy World."""
        return self.world().triggers

    def world_needs(self):
        """The matcher's knowledge of Pharmacy World (what each action needs and gives)."""
        return self.world().needs

    def warm_up(self) -> dict[str, float]:
        """Load everything now; seconds per part: the encoder, the parser, the vectors, every
        stage of the free-text pipeline once on the first stories of the shipped free-text corpus
        (its lazy imports, the matcher's world rules, the drawing), and the compiled solver
        by solving the shipped scenario once. The derivations' caches are not touched."""
        # made when first asked (the class's doc): not at the server's start
        from study_server.workbench.behaviour import agent_behaviour

        def load() -> None:
            pipeline_modules()
            self.encoder()
            if pipeline_module("parsing") is not None:
                self.parser()
            if pipeline_module("action_matching") is not None:
                with contextlib.suppress(ValueError):  # no GloVe: the matcher says so
                    self.vectors().vector("bank")

        def solve() -> None:
            judge = self.judge()
            agent_behaviour(judge.world, judge.world_map, judge.tree, judge.mapping,
                            judge.tree, judge.mapping, triggers=self.world_triggers())

        seconds = {}
        for name, part in (("load", load), ("pipeline", self._run_pipeline_once),
                           ("solver", solve)):
            began = time.perf_counter()
            part()
            seconds[name] = time.perf_counter() - began
        return seconds

    def _run_pipeline_once(self) -> None:
        """Read, cluster, order, draw and match the first stories of the shipped corpus
        with the loaded parser and vectors (nothing kept: it is the first calls' cost, the
        lazy imports and tables, that this pays)."""
        modules = {n: pipeline_module(n) for n in ("reading", "clustering", "ordering",
                                                   "drawing", "action_matching")}
        if modules["reading"] is None or modules["clustering"] is None:
            return
        raw = self.parser()
        path = resources.files("agents") / "data" / WARM_UP_CORPUS
        text = "\n\n".join(path.read_text("utf-8").split("\n\n")[:WARM_UP_STORIES])
        # the grounding's modules, loaded by the warm-up (the class's doc)
        from agents.story_learning.grounding import grounded_mapping
        from agents.story_learning.pipeline import grounded_clustering

        encoder = self.encoder()
        try:
            corpus = modules["reading"].read_stories_text(text, WARM_UP_CORPUS)
            events = modules["clustering"].cluster_events(corpus, parser=raw, encoder=encoder)
            if modules["ordering"] is not None:
                graph = modules["ordering"].learn_plot_graph(events)
                if modules["drawing"] is not None:
                    modules["drawing"].draw_plot_graph(graph, fmt="svg")
            if encoder is not None and events.events:
                world = self.world()
                events, votes = grounded_clustering(events, encoder, world.words, world.needs,
                                                    nlp=getattr(raw, "nlp", None))
                grounded_mapping(events.events, encoder, world.words, votes)
            elif modules["action_matching"] is not None and events.events:
                matching = modules["action_matching"]
                self.world_needs().gains(0)  # builds its table of every action's effects
                matching.propose_mapping(events.events, parser=raw, vectors=self.vectors(),
                                         world_needs=self.world_needs(),
                                         texts=matching.event_texts(events.events, raw))
        except ValueError:  # a stage that cannot run here fails the same way in a request
            return
