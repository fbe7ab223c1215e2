"""A scenario: the map, the corpus, the mapping and the reward settings, built on demand.

Everything an agent is trained and judged on comes from one :class:`Scenario`, so a policy's
``metadata.json`` can name (and hash) exactly what it was trained on.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from agents.mapping import EventMapping, default_mapping_path, load_mapping
from agents.product import ProductMDP, compile_naive_product, compile_story_product
from agents.reward import NaiveReward, StoryReward
from agents.stories.corpus import Story, default_corpus_path, load_corpus
from agents.tree import TrajectoryTree
from agents.world_map import WorldMap, default_map_path, load_map
from agents.world_tables import WorldTables, compile_world

__all__ = ["Scenario", "file_sha256"]


def file_sha256(path: str | Path) -> str:
    """Hash of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(eq=False)
class Scenario:
    """The inputs of training, each a file a researcher can edit (defaults: the paper's)."""

    map_path: Path = field(default_factory=default_map_path)
    stories_path: Path = field(default_factory=default_corpus_path)
    mapping_path: Path = field(default_factory=default_mapping_path)
    failure_probability: float = 0.25
    story_reward: StoryReward = StoryReward()
    naive_reward: NaiveReward = NaiveReward()

    def __post_init__(self) -> None:
        self.map_path = Path(self.map_path)
        self.stories_path = Path(self.stories_path)
        self.mapping_path = Path(self.mapping_path)

    @cached_property
    def world_map(self) -> WorldMap:
        """The parsed map."""
        return load_map(self.map_path)

    @cached_property
    def world(self) -> WorldTables:
        """The world compiled to tables."""
        return compile_world(self.world_map, self.failure_probability)

    @cached_property
    def mapping(self) -> EventMapping:
        """The event-to-action mapping (default: the hand-made one)."""
        return load_mapping(self.mapping_path)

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
    def story_mdp(self) -> ProductMDP:
        """Quixote's MDP on the full tree."""
        return compile_story_product(self.world, self.tree, self.mapping, self.story_reward)

    @cached_property
    def naive_mdp(self) -> ProductMDP:
        """The baseline's MDP."""
        return compile_naive_product(self.world, self.naive_reward)

    def mdp_for(self, agent: str) -> ProductMDP:
        """The MDP an agent is trained (or, for the human, scored) on."""
        if agent in ("quixote", "human"):
            return self.story_mdp
        if agent == "baseline":
            return self.naive_mdp
        raise ValueError(f"unknown agent {agent!r}; expected quixote, baseline or human")

    def describe(self) -> dict:
        """Every input with its hash, for ``metadata.json``."""
        files = {"map": self.map_path, "stories": self.stories_path,
                 "mapping": self.mapping_path}
        return {
            **{key: {"path": str(path), "sha256": file_sha256(path)}
               for key, path in files.items()},
            "failure_probability": self.failure_probability,
            "story_reward": vars(self.story_reward),
            "naive_reward": vars(self.naive_reward),
        }
