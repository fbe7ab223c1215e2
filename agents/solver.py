"""Exact solution of a :class:`~agents.product.ProductMDP` by value iteration.

Used to check that Q-learning converged: along a rollout every greedy action of the learned
policy must be optimal, ``Q*(s, a) >= V*(s) - 1e-6`` (ties allowed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from agents.product import ProductMDP
from agents.rules import TIE_TOLERANCE

__all__ = ["ExactSolution", "solve_exactly"]


@dataclass(frozen=True, eq=False)
class ExactSolution:
    """Optimal values of an MDP."""

    values: np.ndarray
    """float64 ``[P]``: V*(s), 0 in terminal states."""
    q_values: np.ndarray
    """float64 ``[P, A]``: Q*(s, a), NaN where the action is unavailable."""
    sweeps: int

    def is_optimal(self, state: int, action: int) -> bool:
        """Whether ``action`` is optimal in ``state`` (within 1e-6)."""
        return bool(self.q_values[state, action] >= self.values[state] - TIE_TOLERANCE)


def solve_exactly(mdp: ProductMDP, tolerance: float = 1e-10, max_sweeps: int = 10_000,
                  gamma: float = 1.0) -> ExactSolution:
    """Gauss-Seidel value iteration to ``tolerance`` (states swept from last to first)."""
    values, sweeps = _value_iteration(mdp.next_state, mdp.reward, mdp.probability, mdp.mask,
                                      mdp.terminal, gamma, tolerance, max_sweeps)
    if sweeps >= max_sweeps:
        raise ValueError(f"value iteration did not converge in {max_sweeps} sweeps")
    q = (mdp.probability * (mdp.reward + gamma * values[mdp.next_state])).sum(axis=2)
    q[~mdp.mask] = np.nan
    return ExactSolution(values=values, q_values=q, sweeps=sweeps)


@numba.njit(cache=True)
def _value_iteration(next_state, reward, probability, mask, terminal, gamma, tolerance,
                     max_sweeps):
    n, n_actions, _ = next_state.shape
    v = np.zeros(n)
    for sweep in range(1, max_sweeps + 1):
        delta = 0.0
        for s in range(n - 1, -1, -1):
            if terminal[s]:
                continue
            best = -np.inf
            for a in range(n_actions):
                if not mask[s, a]:
                    continue
                value = 0.0
                for o in range(2):
                    p = probability[s, a, o]
                    if p > 0.0:
                        value += p * (reward[s, a, o] + gamma * v[next_state[s, a, o]])
                if value > best:
                    best = value
            change = abs(best - v[s])
            if change > delta:
                delta = change
            v[s] = best
        if delta < tolerance:
            return v, sweep
    return v, max_sweeps
