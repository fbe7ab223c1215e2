"""Generating the replays: each agent under each condition, and a manifest.

The policies come from :func:`agents.policies.obtain_policies`: Quixote, the baseline and the
locality agent are trained (Q-learning, the paper's settings, one seed) or reused from the policy cache, where
each trained policy lives in a directory named after the hash of every setting and input it
depends on; the scripted human needs no training. Each rollout
(:func:`agents.rollout.rollout`) is recorded (:mod:`replays.recording`), validated and
written as ``<agent>-<condition>.json``; the manifest ``manifest.json`` lists every file with
the SHA-256 of its bytes. The same seed gives the same files (``created_at`` aside: set
``SOURCE_DATE_EPOCH``, or pass ``created_at``, for identical bytes).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.conditions import Condition
from agents.policies import AGENTS as POLICY_AGENTS
from agents.policies import LEARNED_AGENTS
from agents.qlearning import QLearningConfig
from replays.manifest import manifest_entry, write_manifest
from replays.recording import replay_from_rollout
from replays.replay_format import created_at_now, replay_bytes

__all__ = [
    "AGENTS",
    "DEFAULT_CACHE_DIR",
    "DEFAULT_EPISODES",
    "GeneratedReplay",
    "record_replays",
    "replay_file_name",
    "write_replays",
]

AGENTS = POLICY_AGENTS
"""The study's agents (:data:`agents.policies.AGENTS`), in the manifest's order (conditions
C1, C2, C3 within each)."""
DEFAULT_CACHE_DIR = Path("policies")
DEFAULT_EPISODES = QLearningConfig().episodes
"""The paper's training budget (the default of :class:`agents.qlearning.QLearningConfig`)."""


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


def record_replays(*, seed: int = 0, episodes: int | None = None,
                   cache_dir: str | Path = DEFAULT_CACHE_DIR, scenario=None,
                   created_at: str | None = None,
                   report: Callable[[str], None] | None = None,
                   played_errands: dict[str, tuple[str, ...]] | None = None,
                   judge=None) -> list[GeneratedReplay]:
    """Train or reuse the policies and record every agent's replays (validated).

    ``played_errands`` (per condition, the most common errand sequence of people's plays,
    :func:`replays.human_plays.played_sequences`) adds the data-driven ``human-played``
    agent's replays, one per condition it covers (``policy_source`` ``plays``).
    ``judge``: the scenario whose tree and mapping judge the rollouts (default:
    ``scenario``; a learned mapping may give one action several events, so replays of a
    learned corpus are judged against the hand-made one). Another world than the shipped
    one has no hand-made corpus: :func:`agents.rollout.rollout` judges its rollouts against
    ``scenario`` as the story reward reads them, as the story learner's report judges its
    agents.
    """
    from agents.policies import obtain_policies, q_table_sha256, settings_sha256
    from agents.rollout import rollout
    from agents.scenario import Scenario

    scenario = scenario or Scenario()
    episodes = DEFAULT_EPISODES if episodes is None else episodes
    config = QLearningConfig(episodes=episodes, seed=seed)
    keys = {agent: settings_sha256(scenario, agent, config) for agent in LEARNED_AGENTS}
    cached = {agent: (Path(cache_dir) / f"{agent}-{key}" / "metadata.json").is_file()
              for agent, key in keys.items()}
    policies = obtain_policies(scenario, seed=seed, episodes=episodes, cache_dir=cache_dir)
    created_at = created_at or created_at_now()
    generated = []
    for agent in AGENTS:
        policy = policies[agent]
        if agent == "human":
            source, identity = "scripted", {"seed": None, "policy_hash": None,
                                            "settings_hash": None}
        else:
            source = "cached" if cached[agent] else "trained"
            identity = {"seed": seed, "policy_hash": q_table_sha256(policy.q),
                        "settings_hash": keys[agent]}
        if report:
            report(f"{agent}: {source}" + (f" (settings {keys[agent]})" if agent in keys
                                           else ""))
        for condition in Condition:
            played = rollout(policy, condition, (judge or scenario).tree,
                             (judge or scenario).mapping, max_steps=config.step_limit)
            replay = replay_from_rollout(played, scenario.world_map, created_at=created_at,
                                         **identity)
            generated.append(GeneratedReplay(agent, condition.label, replay, source))
    if played_errands:
        from agents.errands import PlayedHumanPolicy

        policy = PlayedHumanPolicy(scenario.story_mdp, played_errands)
        if report:
            report(f"{policy.agent}: from plays ({', '.join(policy.sequences)})")
        for condition in Condition:
            if condition.label in policy.sequences:
                played_run = rollout(policy, condition, scenario.tree, scenario.mapping,
                                     max_steps=config.step_limit)
                replay = replay_from_rollout(played_run, scenario.world_map, seed=None,
                                             policy_hash=None, created_at=created_at)
                generated.append(GeneratedReplay(policy.agent, condition.label, replay,
                                                 "plays"))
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
