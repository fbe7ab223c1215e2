"""What the end-to-end tests of a world share: ``quixote stories learn`` in the world, and the
scenario of the folder it writes."""

from __future__ import annotations

from pathlib import Path

from agents.scenario import Scenario
from quixote.cli import main


def learn_in_world(stories: Path, world: Path, out: Path) -> Path:
    """``quixote stories learn STORIES --world WORLD --out OUT``, which must succeed; OUT."""
    assert main(["stories", "learn", str(stories), "--world", str(world), "--out",
                 str(out)]) == 0
    return out


def learned_scenario(world: Path, folder: Path) -> Scenario:
    """The world with the learned folder's clean corpus and mapping."""
    return Scenario(world_path=world, stories_path=folder / "stories.jsonl",
                    mapping_path=folder / "mapping.toml")
