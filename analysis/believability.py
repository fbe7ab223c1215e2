"""How close an agent comes to what people did: the believability measure.

Per condition, an agent's errand sequence (its rollout's non-move actions that changed the
world, :mod:`agents.errands`) is compared with every person's play that got home:

- ``same``: the share of plays whose errand sequence is exactly the agent's;
- ``distance``: the mean normalised edit distance between the agent's sequence and each
  play's (Levenshtein distance over errands divided by the longer length; 0 is identical,
  1 shares nothing in place).

Each comes with a percentile bootstrap interval over players: players are drawn with
replacement (all of a drawn player's plays come along), ``resamples`` times, from a seeded
generator. It is the check a researcher runs before paying for a pairwise study: an agent
far from what players did will hardly pass for one.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from agents.errands import normalised_edit_distance

__all__ = ["Believability", "believability", "plot_believability"]


@dataclass(frozen=True)
class Believability:
    """One agent under one condition against the people's plays."""

    agent: str
    condition: str
    plays: int
    players: int
    same: float
    same_low: float
    same_high: float
    distance: float
    distance_low: float
    distance_high: float
    errands: tuple[str, ...]
    """The agent's errand sequence under this condition."""

    def to_dict(self) -> dict:
        """A JSON-ready dict."""
        return {**asdict(self), "errands": list(self.errands)}


def believability(agent: str, errands: Mapping[str, Sequence[str]], plays: Iterable,
                  resamples: int = 2000, level: float = 0.95,
                  seed: int = 0) -> list[Believability]:
    """The measure per condition for one agent.

    ``errands`` maps each condition to the agent's errand sequence; ``plays`` have
    ``player``, ``condition``, ``errands`` and ``home`` (:class:`replays.human_plays.HumanPlay`);
    only plays that got home count. Conditions without such plays are left out.

    >>> from types import SimpleNamespace as P
    >>> plays = [P(player=f"p{i}", condition="C1", errands=("a", "b"), home=True)
    ...          for i in range(3)] + [P(player="p9", condition="C1", errands=("a",), home=True)]
    >>> [(r.same, r.distance) for r in believability("x", {"C1": ("a", "b")}, plays)]
    [(0.75, 0.125)]
    """
    if isinstance(resamples, bool) or not isinstance(resamples, int) or resamples < 1:
        raise ValueError(f"resamples {resamples!r} is not valid; expected an int >= 1")
    if not 0 < level < 1:
        raise ValueError(f"level {level!r} is not valid; expected a number between 0 and 1")
    by_condition: dict[str, dict[str, list[tuple[float, float]]]] = {}
    for play in plays:
        if play.home and play.condition in errands:
            mine = tuple(errands[play.condition])
            by_condition.setdefault(play.condition, {}).setdefault(play.player, []).append(
                (float(tuple(play.errands) == mine),
                 normalised_edit_distance(mine, tuple(play.errands))))
    rng = np.random.default_rng(seed)
    results = []
    for condition in sorted(by_condition):
        players = list(by_condition[condition].values())
        sums = np.array([[sum(v[0] for v in p), sum(v[1] for v in p), len(p)] for p in players])
        drawn = rng.integers(0, len(players), size=(resamples, len(players)))
        totals = sums[drawn].sum(axis=1)  # [resamples, 3]
        same_draws, distance_draws = totals[:, 0] / totals[:, 2], totals[:, 1] / totals[:, 2]
        tail = 100 * (1 - level) / 2
        total = sums.sum(axis=0)
        results.append(Believability(
            agent=agent, condition=condition, plays=int(total[2]), players=len(players),
            same=float(total[0] / total[2]),
            same_low=float(np.percentile(same_draws, tail)),
            same_high=float(np.percentile(same_draws, 100 - tail)),
            distance=float(total[1] / total[2]),
            distance_low=float(np.percentile(distance_draws, tail)),
            distance_high=float(np.percentile(distance_draws, 100 - tail)),
            errands=tuple(errands[condition])))
    return results


def plot_believability(results: Sequence[Believability], axes=None):
    """Two panels per condition: the share of plays matched and the mean edit distance,
    each agent a point with its bootstrap interval. Returns the two axes."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    agents = list(dict.fromkeys(r.agent for r in results))
    conditions = sorted({r.condition for r in results})
    width = 0.8 / max(len(agents), 1)
    panels = (("same", "share of plays with the same errand sequence"),
              ("distance", "mean normalised edit distance to the plays"))
    for ax, (name, title) in zip(axes, panels, strict=True):
        for k, agent in enumerate(agents):
            mine = {r.condition: r for r in results if r.agent == agent}
            xs = [i - 0.4 + width * (k + 0.5) for i, c in enumerate(conditions) if c in mine]
            rows = [mine[c] for c in conditions if c in mine]
            values = np.array([getattr(r, name) for r in rows])
            low = np.array([getattr(r, f"{name}_low") for r in rows])
            high = np.array([getattr(r, f"{name}_high") for r in rows])
            ax.errorbar(xs, values, yerr=[values - low, high - values], fmt="o", capsize=4,
                        label=agent)
        ax.set_xticks(range(len(conditions)), conditions)
        ax.set_ylim(-0.05, 1.05)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("condition")
    axes[0].legend(fontsize=8, loc="best")
    return axes
