"""The agents behind one interface, and policy directories on disk.

A policy chooses an action from the state of the MDP it acts in (``mdp``): the product state
number and the world state. Quixote, the baseline and the locality agent read their learned
Q-table greedily (ties within 1e-6 go to the lowest action number); the scripted human reads
the world state.
"""

from __future__ import annotations

import hashlib
import json
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from agents.human import HumanScript
from agents.package_version import package_version
from agents.product import ProductMDP
from agents.qlearning import QLearningConfig, greedy_action, train_q_learning
from agents.scenario import Scenario
from agents.solver import solve_exactly

__all__ = [
    "AGENTS",
    "HumanPolicy",
    "LEARNED_AGENTS",
    "Policy",
    "TabularPolicy",
    "UnactableStoriesWarning",
    "load_policy",
    "obtain_policies",
    "q_table_sha256",
    "settings_sha256",
    "save_policy",
    "train_policy",
]

AGENTS = ("quixote", "baseline", "human", "locality")
"""Every agent: the paper's three, then the locality agent (Quixote's reward plus a cost for
starting an errand while another is unfinished, :class:`agents.reward.LocalityReward`)."""
LEARNED_AGENTS = ("quixote", "baseline", "locality")
"""The agents that learn from a reward (the human is scripted)."""
POLICY_FORMAT = "quixote-policy"
POLICY_VERSION = 1


class UnactableStoriesWarning(UserWarning):
    """The corpus tells orders the world cannot act out (see :mod:`agents.feasibility`)."""


class Policy(Protocol):
    """What a rollout needs of an agent."""

    agent: str
    mdp: ProductMDP

    def act(self, state: int, world_state) -> int:
        """The action in product state ``state`` (whose world state is ``world_state``)."""
        ...


@dataclass(eq=False)
class TabularPolicy:
    """A greedy policy over a Q-table (learned, or exact from value iteration)."""

    agent: str
    mdp: ProductMDP
    q: np.ndarray
    metadata: dict

    def act(self, state: int, world_state) -> int:
        """The greedy action, ties to the lowest action number."""
        return self.mdp.world.world.action_type(greedy_action(self.q[state], self.mdp.mask[state]))


@dataclass(eq=False)
class HumanPolicy:
    """The scripted human, scored on Quixote's story reward."""

    mdp: ProductMDP
    agent: str = "human"

    def __post_init__(self) -> None:
        self._script = HumanScript(self.mdp.world.world)

    def act(self, state: int, world_state) -> int:
        """The script's action."""
        return self._script.act(world_state)


def train_policy(scenario: Scenario, agent: str, config: QLearningConfig = QLearningConfig(),
                 solver: str = "q-learning", progress: bool = False) -> TabularPolicy:
    """Train a learned agent (``solver`` "q-learning", or "exact" value iteration)."""
    if agent not in LEARNED_AGENTS:
        raise ValueError(f"only {', '.join(LEARNED_AGENTS)} are trained, got agent {agent!r}")
    if solver not in ("q-learning", "exact"):
        raise ValueError(f"unknown solver {solver!r}; expected q-learning or exact")
    started = time.perf_counter()
    unactable = [] if agent == "baseline" else scenario.unactable_edges
    if unactable:
        shown = "; ".join(edge.describe() for edge in unactable[:3])
        more = f"; and {len(unactable) - 3} more" if len(unactable) > 3 else ""
        warnings.warn(UnactableStoriesWarning(
            f"{scenario.stories_path}: {len(unactable)} tree edge(s) cannot be acted out, "
            f"training anyway: {shown}{more}"), stacklevel=2)
    mdp = scenario.mdp_for(agent)
    compiled = time.perf_counter()
    if solver == "exact":
        solution = solve_exactly(mdp, gamma=config.gamma)
        q, stats = solution.q_values, {"sweeps": solution.sweeps}
    else:
        q, stats = train_q_learning(mdp, config, progress=progress)
    finished = time.perf_counter()
    metadata = {
        "format": POLICY_FORMAT,
        "version": POLICY_VERSION,
        "package_version": package_version(),
        "agent": agent,
        "solver": solver,
        "q_learning": config.to_dict(),
        "scenario": scenario.describe(),
        "states": mdp.n_states,
        "tree_nodes": mdp.tree.n_nodes if mdp.tree is not None else 0,
        "statistics": stats,
        "unactable_edges": [edge.describe() for edge in unactable],
        "seconds": {"build_tables": round(compiled - started, 4),
                    "learn": round(finished - compiled, 4)},
        "created_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    return TabularPolicy(agent, mdp, q, metadata)


def save_policy(policy: TabularPolicy, directory: str | Path) -> Path:
    """Write ``q.npy``, ``states.npy`` (world state and node of each row) and ``metadata.json``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    np.save(directory / "q.npy", policy.q)
    np.save(directory / "states.npy", np.stack([policy.mdp.world_state, policy.mdp.node]))
    metadata = {**policy.metadata, "q_sha256": q_table_sha256(policy.q)}
    (directory / "metadata.json").write_text(json.dumps(metadata, indent=2) + "\n")
    return directory


def load_policy(directory: str | Path, scenario: Scenario | None = None) -> TabularPolicy:
    """Read a policy directory; its MDP is rebuilt from the recorded inputs and checked."""
    directory = Path(directory)
    meta_path = directory / "metadata.json"
    if not meta_path.is_file():
        raise FileNotFoundError(f"{directory} is not a policy directory (no metadata.json)")
    metadata = json.loads(meta_path.read_text())
    if metadata.get("format") != POLICY_FORMAT or metadata.get("version") != POLICY_VERSION:
        raise ValueError(f"{meta_path}: format {metadata.get('format')!r} version "
                         f"{metadata.get('version')!r}; expected {POLICY_FORMAT!r} "
                         f"version {POLICY_VERSION}")
    if scenario is None:
        recorded = metadata["scenario"]
        files = [key for key in ("map", "stories", "mapping", "plot_graph", "world")
                 if key in recorded]
        for key in files:
            path = Path(recorded[key]["path"])
            if not path.is_file():
                relative = "" if path.is_absolute() else f" (relative to {Path.cwd()})"
                raise FileNotFoundError(
                    f"{meta_path}: the {key.replace('_', ' ')} file this policy was trained on, "
                    f"{path}{relative}, does not exist; restore it or retrain the policy")
        kwargs = {"plot_graph_path": recorded["plot_graph"]["path"]
                  } if "plot_graph" in recorded else {}
        if "world" in recorded:  # a policy trained before worlds were files is Pharmacy World's
            kwargs["world_path"] = recorded["world"]["path"]
        scenario = Scenario(
            map_path=recorded["map"]["path"],
            stories_path=recorded["stories"]["path"],
            mapping_path=recorded["mapping"]["path"],
            failure_probability=recorded["failure_probability"],
            min_support=recorded.get("min_support", 1), **kwargs,
        )
        described = scenario.describe()
        for key in files:
            if described[key]["sha256"] != recorded[key]["sha256"]:
                raise ValueError(f"{meta_path}: the {key} file {recorded[key]['path']} changed "
                                 f"since this policy was trained; retrain it")
    mdp = scenario.mdp_for(metadata["agent"])
    q = np.load(directory / "q.npy")
    states = np.load(directory / "states.npy")
    if (q.shape != mdp.mask.shape or not np.array_equal(states[0], mdp.world_state)
            or not np.array_equal(states[1], mdp.node)):
        raise ValueError(f"{directory}: the Q-table does not match the rebuilt MDP "
                         f"({q.shape} vs {mdp.mask.shape})")
    return TabularPolicy(metadata["agent"], mdp, q, metadata)


def settings_sha256(scenario: Scenario, agent: str, config: QLearningConfig,
                    solver: str = "q-learning") -> str:
    """A hash of everything a trained policy depends on: the cache key of its directory."""
    described = scenario.describe()
    for key, value in described.items():
        if isinstance(value, dict) and value.keys() == {"path", "sha256"}:
            described[key] = value["sha256"]  # an input file: its content, not where it lies
    if scenario.is_shipped_world:
        # The shipped world file is part of the package, as its rules were when they were
        # code; the package version is in the key. Left out, the keys of the policies
        # trained before worlds were files stay valid.
        del described["world"]
    key = json.dumps({"agent": agent, "solver": solver, "config": config.to_dict(),
                      "scenario": described, "version": package_version()}, sort_keys=True)
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def obtain_policies(scenario: Scenario | None = None, seed: int = 0, episodes: int = 200_000,
                    cache_dir: str | Path | None = None,
                    progress: bool = False) -> dict[str, Policy]:
    """Every agent: Quixote, the baseline and the locality agent trained (or reused from
    ``cache_dir``, keyed by a hash of every setting and input), and the scripted human."""
    scenario = scenario or Scenario()
    config = QLearningConfig(episodes=episodes, seed=seed)
    policies: dict[str, Policy] = {}
    for agent in LEARNED_AGENTS:
        directory = None
        if cache_dir is not None:
            directory = Path(cache_dir) / f"{agent}-{settings_sha256(scenario, agent, config)}"
        if directory is not None and (directory / "metadata.json").is_file():
            policies[agent] = load_policy(directory, scenario)
            continue
        policy = train_policy(scenario, agent, config, progress=progress)
        if directory is not None:
            save_policy(policy, directory)
            policy.metadata["directory"] = str(directory)
        policies[agent] = policy
    policies["human"] = HumanPolicy(scenario.story_mdp)
    return policies


def q_table_sha256(q: np.ndarray) -> str:
    """Hash of a Q-table's bytes: the ``policy_hash`` that replays record."""
    return hashlib.sha256(np.ascontiguousarray(q).tobytes()).hexdigest()
