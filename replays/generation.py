"""Generating the study's nine replays: each agent under each condition, and a manifest.

Quixote and the baseline are trained with :func:`agents.policies.train_policy` (Q-learning,
the paper's settings, one seed) or reused from the policy cache, where each trained policy
lives in a directory named after the hash of every setting it depends on (agent, Q-learning
settings, and the hashes of the map, corpus and mapping files; not their paths). The scripted
human needs no training. Each rollout (:func:`agents.rollout.rollout`) is recorded
(:mod:`replays.recording`), validated and written as ``<agent>-<condition>.json``; the
manifest ``manifest.json`` lists every file with the SHA-256 of its bytes. The same seed
gives the same files (``created_at`` aside: set ``SOURCE_DATE_EPOCH`` for identical bytes).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from agents.conditions import Condition
from replays.manifest import manifest_entry, write_manifest
from replays.recording import replay_from_rollout
from replays.replay_format import created_at_now, replay_bytes

__all__ = [
    "AGENTS",
    "DEFAULT_CACHE_DIR",
    "GeneratedReplay",
    "obtain_policy",
    "record_replays",
    "replay_file_name",
    "settings_hash",
    "write_replays",
]

AGENTS = ("quixote", "baseline", "human")
"""The study's agents, in the manifest's order (conditions C1, C2, C3 within each)."""
DEFAULT_CACHE_DIR = Path("policies")


@dataclass(frozen=True)
class GeneratedReplay:
    """One recorded replay and how its policy was had."""

    agent: str
    condition: str
    replay: dict[str, Any]
    policy_source: str
    """``trained``, ``cached`` or ``scripted``."""


def replay_file_name(agent: str, condition: str) -> str:
    """``quixote-C1.json`` and so on."""
    return f"{agent}-{condition}.json"


def settings_hash(scenario, agent: str, config) -> str:
    """SHA-256 of everything a learned policy depends on (file contents, not paths)."""
    described = scenario.describe()
    for key in ("map", "stories", "mapping"):
        described[key] = {"sha256": described[key]["sha256"]}
    settings = {"agent": agent, "q_learning": config.to_dict(), "scenario": described}
    return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()


def obtain_policy(scenario, agent: str, config, cache_dir: str | Path = DEFAULT_CACHE_DIR):
    """``(policy, settings_hash, "trained" | "cached")`` for Quixote or the baseline."""
    from agents.policies import load_policy, save_policy, train_policy

    digest = settings_hash(scenario, agent, config)
    directory = Path(cache_dir) / f"{agent}-{digest[:16]}"
    if (directory / "metadata.json").is_file():
        try:
            return load_policy(directory, scenario), digest, "cached"
        except ValueError:
            pass  # a stale or damaged entry: train again and overwrite it
    policy = train_policy(scenario, agent, config)
    save_policy(policy, directory)
    return policy, digest, "trained"


def _q_hash(policy) -> str:
    import numpy as np

    return hashlib.sha256(np.ascontiguousarray(policy.q).tobytes()).hexdigest()


def record_replays(*, seed: int = 0, episodes: int | None = None,
                   cache_dir: str | Path = DEFAULT_CACHE_DIR, scenario=None,
                   created_at: str | None = None,
                   report: Callable[[str], None] | None = None) -> list[GeneratedReplay]:
    """Train or reuse the policies and record all nine replays (validated)."""
    from agents.policies import HumanPolicy
    from agents.qlearning import QLearningConfig
    from agents.rollout import rollout
    from agents.scenario import Scenario

    scenario = scenario or Scenario()
    config = QLearningConfig(seed=seed)
    if episodes is not None:
        config = replace(config, episodes=episodes)
    created_at = created_at or created_at_now()
    world = scenario.world_map
    generated = []
    for agent in AGENTS:
        if agent == "human":
            policy, identity, source = HumanPolicy(scenario.mdp_for("human")), None, "scripted"
            policy_seed = policy_hash = None
        else:
            policy, identity, source = obtain_policy(scenario, agent, config, cache_dir)
            policy_seed, policy_hash = seed, _q_hash(policy)
        if report:
            report(f"{agent}: {source}" + (f" (settings {identity[:16]})" if identity else ""))
        for condition in Condition:
            played = rollout(policy, condition, scenario.tree, scenario.mapping,
                             max_steps=config.step_limit)
            replay = replay_from_rollout(played, world, seed=policy_seed,
                                         policy_hash=policy_hash, settings_hash=identity,
                                         created_at=created_at)
            generated.append(GeneratedReplay(agent, condition.label, replay, source))
    return generated


def write_replays(generated: Iterable[GeneratedReplay], out_dir: str | Path) -> dict[str, Any]:
    """Write each replay and ``manifest.json`` into ``out_dir``; return the manifest."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    entries = []
    for item in generated:
        name = replay_file_name(item.agent, item.condition)
        data = replay_bytes(item.replay)
        (out_dir / name).write_bytes(data)
        entries.append(manifest_entry(item.agent, item.condition, name, data))
    return write_manifest(entries, out_dir)
