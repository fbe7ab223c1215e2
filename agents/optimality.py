"""Did Q-learning find the optimum? Its greedy policy held against value iteration's.

Q-learning's table is an estimate: after a given number of episodes its greedy policy may
still take an action that value iteration, which solves the same MDP exactly in a fraction of
a second, knows to be worse. Along the rollout of each condition (C1-C3, examinations
forced) every greedy action must be optimal, ``Q*(s, a) >= V*(s) - 1e-6`` (ties allowed, the
tolerance of :data:`agents.rules.TIE_TOLERANCE`), and the rollout must end in a terminal
state. :func:`compare_with_exact` says, per condition, whether that holds and, where it does
not, the first step where the learned agent leaves the optimum: its action, the optimal
ones, and what the step loses in expected return.

Plain Q-learning on a tree where two errands almost tie can land on either side of the tie
depending on the last bits of a value, so the remedy is named with the verdict: more
episodes, or one of Q-learning's options (``--expected-outcomes``, ``--optimistic``).
"""

from __future__ import annotations

from dataclasses import dataclass

from agents.conditions import Condition
from agents.policies import TabularPolicy
from agents.rollout import walk
from agents.solver import ExactSolution, solve_exactly

__all__ = ["REMEDY", "ConditionOptimality", "Optimality", "compare_with_exact"]

REMEDY = ("train with more episodes (--episodes), or with --expected-outcomes or --optimistic, "
          "or use value iteration's agent (--solver exact)")
"""What to do when Q-learning's agent is not value iteration's."""


@dataclass(frozen=True)
class ConditionOptimality:
    """One condition's verdict."""

    condition: Condition
    optimal: bool
    """Every greedy action along the rollout is optimal and the rollout gets home."""
    step: int | None = None
    """The first step (1-based) whose action is not optimal; None when every one is."""
    action: str = ""
    """That step's action, as labelled."""
    optimal_actions: tuple[str, ...] = ()
    """What value iteration would do there (every action within the tolerance of V*)."""
    loss: float = 0.0
    """V*(s) - Q*(s, action) at that step: the expected return the step gives away."""
    terminated: bool = True
    steps: int = 0

    def describe(self) -> str:
        """One line: equal, or where and how it differs."""
        label = self.condition.label
        if self.optimal:
            return f"{label}: Q-learning's agent equals value iteration's ({self.steps} steps)"
        if self.step is None:
            return f"{label}: Q-learning's agent does not get home in {self.steps} steps"
        return (f"{label}: Q-learning's agent differs from value iteration's at step "
                f"{self.step}: {self.action} where the optimum is "
                f"{' or '.join(self.optimal_actions)} (it gives away {self.loss:.2f} of "
                f"expected return)")


@dataclass(frozen=True)
class Optimality:
    """The verdict in every condition."""

    conditions: tuple[ConditionOptimality, ...]

    @property
    def optimal(self) -> bool:
        """Q-learning's agent is value iteration's in every condition."""
        return all(c.optimal for c in self.conditions)

    def lines(self) -> list[str]:
        """One line per condition, then the remedy when any condition differs."""
        out = [c.describe() for c in self.conditions]
        if not self.optimal:
            out.append(f"to reach the optimum: {REMEDY}")
        return out

    def to_dict(self) -> dict:
        """For JSON: per condition, ``optimal`` and where it differs."""
        return {c.condition.label: {"optimal": c.optimal, "step": c.step, "action": c.action,
                                    "optimal_actions": list(c.optimal_actions),
                                    "loss": round(c.loss, 6), "terminated": c.terminated,
                                    "steps": c.steps}
                for c in self.conditions}


def compare_with_exact(policy: TabularPolicy,
                       solution: ExactSolution | None = None) -> Optimality:
    """Hold ``policy``'s greedy rollouts in C1-C3 against the exact solution of its own MDP
    (solved here when ``solution`` is not given)."""
    mdp = policy.mdp
    solution = solution if solution is not None else solve_exactly(mdp)
    world = mdp.world
    verdicts = []
    for condition in Condition:
        first = None
        steps = 0
        state = 0
        for steps, (state, action, _slot, next_state) in enumerate(walk(policy, condition),
                                                                     start=1):
            if first is None and not solution.is_optimal(state, int(action)):
                here = world.states[mdp.world_state[state]]
                best = tuple(
                    world.world.action_label(a, world.world.action_place(here, a))
                    for a in type(action)
                    if mdp.mask[state, a] and solution.is_optimal(state, int(a)))
                label = world.world.action_label(action, world.world.action_place(here, action))
                first = (steps, label,
                         best, float(solution.values[state] - solution.q_values[state, action]))
            state = next_state
        terminated = bool(mdp.terminal[state])
        if first is None:
            verdicts.append(ConditionOptimality(condition, terminated, terminated=terminated,
                                                steps=steps))
        else:
            verdicts.append(ConditionOptimality(condition, False, *first,
                                                terminated=terminated, steps=steps))
    return Optimality(tuple(verdicts))
