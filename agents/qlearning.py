"""Tabular Q-learning with epsilon-greedy exploration (paper 4.4, 5.2).

The rule, in plain words: each episode starts in state 0. With probability epsilon the agent
takes a uniformly random available action, else the available action of highest Q-value;
actions of exactly equal value share that choice at random (so no branch of a tie gets every
update; the seed makes it reproducible). After the step from ``s`` by ``a`` to ``s2`` with
reward ``r``,

    Q[s, a] += alpha * (r + gamma * max_{a' available in s2} Q[s2, a'] - Q[s, a])

with the max taken as 0 when ``s2`` is terminal.

Two options, off by default (the paper's rule), make learning agree with value iteration on
near ties (measured by ``benchmarks/learning_family.py``): ``expected_outcomes`` updates an
examination towards the mean of its two outcomes, weighted by the world's probabilities
(the drawn outcome still moves the agent), which removes the noise a 25% failure puts into
Q; ``optimistic`` starts Q at an upper bound on the return still to come (the story reward
left below the state's node), so a branch left unexplored looks good until it is tried,
instead of staying under a zero start that the positive story reward never corrects. Epsilon decays linearly from
``epsilon_start`` to ``epsilon_end`` over the episodes (episode ``k`` of ``n`` uses
``epsilon_start + (epsilon_end - epsilon_start) * k / n``); alpha likewise from ``alpha`` to
``alpha_end`` when that is set. An episode ends at a terminal state or after ``step_limit``
steps (a truncated episode bootstraps like any other step). Q starts at ``initial_q``.

Exploration and the max are restricted to the action mask (the actions that are available
and change the state). The loop itself is compiled with numba in :func:`_train_episodes`;
it implements exactly the lines above.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numba
import numpy as np

from agents.env import DEFAULT_STEP_LIMIT
from agents.product import ProductMDP
from agents.rules import TIE_TOLERANCE

__all__ = ["QLearningConfig", "greedy_action", "train_q_learning"]


@dataclass(frozen=True)
class QLearningConfig:
    """Every setting of a Q-learning run; the defaults are the paper's."""

    episodes: int = 200_000
    """Training episodes (the paper: 200,000)."""
    epsilon_start: float = 0.8
    """Exploration rate of the first episode (the paper: 0.8)."""
    epsilon_end: float = 0.0
    """Exploration rate reached at the last episode (linear decay)."""
    alpha: float = 0.5
    """Learning rate (the paper: 0.5)."""
    alpha_end: float | None = None
    """If set, alpha decays linearly to this value (0.05 removes rare one-step loops)."""
    gamma: float = 1.0
    """Discount factor (the paper: 1.0)."""
    step_limit: int = DEFAULT_STEP_LIMIT
    """Steps after which an episode is truncated."""
    initial_q: float = 0.0
    """Initial value of every Q[s, a]."""
    seed: int = 0
    """Seed of the exploration and the examination outcomes; same seed, same Q-table."""
    optimistic: bool = False
    """Start Q at the MDP's upper bound on the return still to come
    (:attr:`~agents.product.ProductMDP.value_bound`) instead of ``initial_q``."""
    expected_outcomes: bool = False
    """Update an examination towards the mean over its two outcomes (their probabilities
    are the world's) instead of the one outcome drawn; the drawn one still moves the agent."""

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"episodes must be positive, got {self.episodes!r}")
        for name in ("epsilon_start", "epsilon_end", "alpha", "gamma"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {value!r}")
        if self.alpha_end is not None and not 0.0 < self.alpha_end <= 1.0:
            raise ValueError(f"alpha_end must lie in (0, 1], got {self.alpha_end!r}")
        if self.step_limit < 1:
            raise ValueError(f"step_limit must be positive, got {self.step_limit!r}")

    def to_dict(self) -> dict:
        """Every setting, for ``metadata.json``."""
        return asdict(self)


def train_q_learning(mdp: ProductMDP, config: QLearningConfig = QLearningConfig(),
                     progress: bool = False,
                     on_progress: Callable[[int, int], None] | None = None
                     ) -> tuple[np.ndarray, dict]:
    """Learn a Q-table ``[P, A]`` on ``mdp``; also return run statistics (total steps).

    ``progress`` shows a progress bar over episodes; ``on_progress(done, episodes)`` is
    called after each fiftieth of them. Neither changes the result.
    """
    q = np.full(mdp.mask.shape, config.initial_q, dtype=np.float64)
    if config.optimistic:
        if mdp.value_bound is None:
            raise ValueError("optimistic Q-learning needs an MDP with a value_bound")
        q[:] = mdp.value_bound[:, None]
    q[~mdp.mask] = -np.inf  # never chosen; keeps max() over available actions honest
    q[mdp.terminal] = 0.0
    action_start, action_list = _action_lists(mdp.mask)
    fail_probability = mdp.probability[:, :, 1].copy()
    chunks = 50 if progress or on_progress is not None else 1
    bounds = np.linspace(0, config.episodes, chunks + 1).astype(np.int64)
    alpha_end = config.alpha if config.alpha_end is None else config.alpha_end
    bar = None
    if progress:
        # tqdm only with a progress bar
        from tqdm import tqdm

        bar = tqdm(total=config.episodes, unit="episode", unit_scale=True, desc="Q-learning")
    steps = 0
    _seed(config.seed)
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        steps += _train_episodes(
            q, mdp.next_state, mdp.reward, mdp.examination, fail_probability, mdp.terminal,
            action_start, action_list, int(lo), int(hi), config.episodes,
            config.epsilon_start, config.epsilon_end, config.alpha, alpha_end, config.gamma,
            config.step_limit, config.expected_outcomes,
        )
        if bar is not None:
            bar.update(int(hi - lo))
        if on_progress is not None:
            on_progress(int(hi), config.episodes)
    if bar is not None:
        bar.close()
    q[~mdp.mask] = np.nan  # unavailable actions have no value
    return q, {"environment_steps": int(steps)}


def greedy_action(q_row: np.ndarray, mask_row: np.ndarray) -> int:
    """The available action of highest value; values within 1e-6 tie, the lowest number wins."""
    values = np.where(mask_row, q_row, -np.inf)
    best = values.max()
    if best == -np.inf:
        raise ValueError("no action is available in this state (is it terminal?)")
    return int(np.flatnonzero(values >= best - TIE_TOLERANCE)[0])


def _action_lists(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CSR form of the mask: state s's actions are action_list[start[s]:start[s + 1]]."""
    counts = mask.sum(axis=1)
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return start, np.nonzero(mask)[1].astype(np.int64)


@numba.njit(cache=True)
def _seed(seed):
    np.random.seed(seed)


@numba.njit(cache=True)
def _train_episodes(q, next_state, reward, examination, fail_probability, terminal,
                    action_start, action_list, first, last, episodes,
                    epsilon_start, epsilon_end, alpha_start, alpha_end, gamma, step_limit,
                    expected_outcomes):
    steps = 0
    for episode in range(first, last):
        progress = episode / episodes
        epsilon = epsilon_start + (epsilon_end - epsilon_start) * progress
        alpha = alpha_start + (alpha_end - alpha_start) * progress
        s = 0
        for _ in range(step_limit):
            lo, hi = action_start[s], action_start[s + 1]
            if np.random.random() < epsilon:
                a = action_list[lo + np.random.randint(hi - lo)]
            else:
                # The best available action; equal values share the choice at random
                # (reservoir sampling), so no branch gets every update of a tie.
                a = action_list[lo]
                tied = 1
                for i in range(lo + 1, hi):
                    value = q[s, action_list[i]]
                    if value > q[s, a]:
                        a, tied = action_list[i], 1
                    elif value == q[s, a]:
                        tied += 1
                        if np.random.randint(tied) == 0:
                            a = action_list[i]
            o = 0
            if examination[s, a] and np.random.random() < fail_probability[s, a]:
                o = 1
            s2 = next_state[s, a, o]
            if expected_outcomes and examination[s, a]:
                p_fail = fail_probability[s, a]
                target = ((1.0 - p_fail) * _target(q, next_state[s, a, 0], reward[s, a, 0],
                                                   terminal, action_start, action_list, gamma)
                          + p_fail * _target(q, next_state[s, a, 1], reward[s, a, 1],
                                             terminal, action_start, action_list, gamma))
            else:
                target = _target(q, s2, reward[s, a, o], terminal, action_start, action_list,
                                 gamma)
            q[s, a] += alpha * (target - q[s, a])
            steps += 1
            s = s2
            if terminal[s]:
                break
    return steps


@numba.njit(cache=True)
def _target(q, s2, r, terminal, action_start, action_list, gamma):
    """r + gamma * max over the actions available in s2 (0 beyond a terminal state)."""
    if terminal[s2]:
        return r
    best = -np.inf
    for i in range(action_start[s2], action_start[s2 + 1]):
        if q[s2, action_list[i]] > best:
            best = q[s2, action_list[i]]
    return r + gamma * best
