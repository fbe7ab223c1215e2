"""A scenario: the world, its map, the corpus, the mapping and the reward settings, built on
demand.

Everything an agent is trained and judged on comes from one :class:`Scenario`, so a policy's
``metadata.json`` can name (and hash) exactly what it was trained on.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from agents.feasibility import UnactableEdge, unactable_edges
from agents.locality import Errands, interrupting_nodes, load_errands
from agents.mapping import EventMapping, default_mapping_path, load_mapping
from agents.product import ProductMDP, compile_naive_product, compile_story_product
from agents.reward import LocalityReward, NaiveReward, StoryReward
from agents.stories.corpus import Story, default_corpus_path, load_corpus
from agents.stories.plot_graph import default_plot_graph_path
from agents.tree import TrajectoryTree, check_min_support, skipped_events
from agents.world import World
from agents.world_file import default_world_path, grid_path, is_default_world, load_world
from agents.world_tables import WorldTables, compile_world

__all__ = ["Scenario", "file_sha256"]


def file_sha256(path: str | Path) -> str:
    """Hash of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(eq=False)
class Scenario:
    """The inputs of training, each a file a researcher can edit (defaults: the paper's)."""

    map_path: Path | None = None
    """The map file (None: the world file's own grid, for Pharmacy World its map file)."""
    stories_path: Path = field(default_factory=default_corpus_path)
    mapping_path: Path = field(default_factory=default_mapping_path)
    failure_probability: float | None = None
    """Replaces every uncertain action's probability of failure (None: the world file's,
    0.25 for Pharmacy World's examination)."""
    story_reward: StoryReward = StoryReward()
    naive_reward: NaiveReward = NaiveReward()
    plot_graph_path: Path = field(default_factory=default_plot_graph_path)
    """The plot graph whose errands the locality agent keeps apart."""
    locality_reward: LocalityReward = LocalityReward()
    min_support: int = 1
    """Branches told by fewer stories are pruned from the tree agents learn on (1: the
    paper's rule, every story counts). Rollouts are still judged on the full tree."""
    world_path: Path = field(default_factory=default_world_path)
    """The world file (default: Pharmacy World)."""

    def __post_init__(self) -> None:
        # Resolved, so that a policy names its inputs wherever it is read from.
        self.world_path = Path(self.world_path).resolve()
        own_grid = grid_path(self.world_path).resolve()
        self.map_path = own_grid if self.map_path is None else Path(self.map_path).resolve()
        self._own_grid = self.map_path == own_grid
        self.stories_path = Path(self.stories_path).resolve()
        self.mapping_path = Path(self.mapping_path).resolve()
        self.plot_graph_path = Path(self.plot_graph_path).resolve()
        check_min_support(self.min_support)

    @cached_property
    def world_map(self) -> World:
        """The world on its map (a :class:`~agents.world.World` answers as its map does)."""
        return load_world(self.world_path, map_path=None if self._own_grid else self.map_path)

    @cached_property
    def world(self) -> WorldTables:
        """The world compiled to tables."""
        return compile_world(self.world_map, self.failure_probability)

    @property
    def is_shipped_world(self) -> bool:
        """Whether the world is the shipped Pharmacy World (whose file is part of the package,
        as its rules were when they were code)."""
        return is_default_world(self.world_path)

    @cached_property
    def mapping(self) -> EventMapping:
        """The event-to-action mapping (default: the hand-made one), read for the world."""
        if self.is_shipped_world:
            return load_mapping(self.mapping_path)
        if self.mapping_path == default_mapping_path().resolve():
            raise ValueError(f"{self.world_path}: the shipped mapping is Pharmacy World's; give "
                             f"this world's stories and mapping (--stories FILE --mapping FILE)")
        return load_mapping(self.mapping_path, self.world_map)

    @cached_property
    def stories(self) -> list[Story]:
        """The corpus."""
        return load_corpus(self.stories_path, self.mapping.vocabulary)

    @cached_property
    def tree(self) -> TrajectoryTree:
        """The trajectory tree of the corpus, without the events the mapping removes
        (paper 6.1; importances stay those of the whole corpus)."""
        tree = TrajectoryTree.from_stories([s.names for s in self.stories])
        for event in self.mapping.removed:
            tree = tree.without_event(event)
        return tree

    @cached_property
    def tree_for_learning(self) -> TrajectoryTree:
        """The tree agents learn on: the full tree, less branches under ``min_support``."""
        return self.tree if self.min_support == 1 else self.tree.pruned(self.min_support)

    @cached_property
    def unactable_edges(self) -> list[UnactableEdge]:
        """The edges of the learning tree whose event can never follow its parent's in the
        world (:mod:`agents.feasibility`). An event may go untold where the plot graph says
        storytellers skip it, or where the corpus shows a storyteller skipping it (a learned
        corpus's events are not the plot graph's)."""
        skippable = self.errands.optional | skipped_events(s.names for s in self.stories)
        return unactable_edges(self.world, self.tree_for_learning, self.mapping, skippable)

    @cached_property
    def errands(self) -> Errands:
        """The errands of the plot graph's scenes, and the events storytellers may skip."""
        return load_errands(self.plot_graph_path)

    @cached_property
    def story_mdp(self) -> ProductMDP:
        """Quixote's MDP (on the full tree unless ``min_support`` prunes it)."""
        return compile_story_product(self.world, self.tree_for_learning, self.mapping,
                                     self.story_reward)

    @cached_property
    def locality_mdp(self) -> ProductMDP:
        """The locality agent's MDP: Quixote's states, the reward with the locality term."""
        tree = self.tree_for_learning
        return compile_story_product(self.world, tree, self.mapping, self.locality_reward,
                                     interrupting_nodes(tree, self.errands))

    @cached_property
    def naive_mdp(self) -> ProductMDP:
        """The baseline's MDP."""
        return compile_naive_product(self.world, self.naive_reward)

    def mdp_for(self, agent: str) -> ProductMDP:
        """The MDP an agent is trained (or, for the human, scored) on."""
        if agent in ("quixote", "human", "human-played"):
            return self.story_mdp
        if agent == "baseline":
            return self.naive_mdp
        if agent == "locality":
            return self.locality_mdp
        raise ValueError(f"unknown agent {agent!r}; expected quixote, baseline, human or "
                         f"locality")

    @property
    def resolved_failure_probability(self) -> float | None:
        """The probability the uncertain actions fail: the one given, or the world file's when
        its uncertain actions share one."""
        if self.failure_probability is not None:
            return float(self.failure_probability)
        shared = {a.failure_probability for a in self.world_map.rules.actions if a.uncertain}
        return float(shared.pop()) if len(shared) == 1 else None

    def describe(self) -> dict:
        """Every input with its hash, for ``metadata.json``."""
        files = {"map": self.map_path, "stories": self.stories_path,
                 "mapping": self.mapping_path, "plot_graph": self.plot_graph_path,
                 "world": self.world_path}
        return {
            **{key: {"path": str(path), "sha256": file_sha256(path)}
               for key, path in files.items()},
            "failure_probability": self.resolved_failure_probability,
            "story_reward": vars(self.story_reward),
            "naive_reward": vars(self.naive_reward),
            "locality_reward": vars(self.locality_reward),
            "min_support": self.min_support,
        }
