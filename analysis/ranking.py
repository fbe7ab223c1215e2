"""A ranking of every agent of a study: the Davidson model (Bradley-Terry with ties).

Each answer is one comparison of two agents ``i`` and ``j`` with three outcomes. With
strengths ``pi = exp(theta)`` and a tie parameter ``nu > 0`` (Davidson 1970)::

    P(i judged more humanlike) = pi_i / D,   P(j) = pi_j / D,
    P(both equally)            = nu sqrt(pi_i pi_j) / D,   D = pi_i + pi_j + nu sqrt(pi_i pi_j)

The log-strengths ``theta`` are identified up to a constant and reported centred (they sum
to zero); a difference of 1 means the stronger agent is chosen e^1 = 2.7 times as often as
the weaker one among decisive answers. The model is fitted by maximum likelihood
(scipy.optimize, with the analytic gradient) to every comparison of the study, whatever
agents it holds, and its intervals come from a bootstrap that resamples *participants*
(all of a participant's answers together), not answers.

A resample in which some agent has only wins or only losses (or no answers at all: an agent
with a handful of answers often does) has no finite strengths; fitted anyway, it returns
wherever the optimiser stopped, and a few such resamples stretch every interval (the
strengths are centred, so one agent's divergence moves all). Such resamples are not fitted
and not dropped: each is counted below every estimate for the lower bound and above every
estimate for the upper bound, which can only widen the intervals. When they are more than
the interval may leave at one end (a 95% interval of 1,000 resamples: 25 of them), the
intervals are not estimable: :class:`AgentStrength` holds ``None`` for them, a warning names
the agent most often left unlinked, and the report says so.

The input is a tidy frame of pairwise outcomes, one row per answer: ``agent``, ``opponent``,
``result`` (``win``, ``loss`` or ``tie``, from ``agent``'s side) and, for the bootstrap,
``participant``. :func:`pairwise_outcomes` makes it from the study's answers.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import optimize

__all__ = [
    "AgentStrength",
    "DavidsonFit",
    "Ranking",
    "fit_davidson",
    "pair_counts",
    "pairwise_outcomes",
    "rank_agents",
]

RESULTS = ("win", "loss", "tie")
_FROM_CHOICE = {"quixote": "win", "other": "loss", "both": "tie"}


@dataclass(frozen=True)
class DavidsonFit:
    """The maximum-likelihood Davidson model."""

    agents: tuple[str, ...]
    """The agents, in the order of ``strengths``."""
    strengths: tuple[float, ...]
    """Centred log-strengths (they sum to zero)."""
    tie_parameter: float
    """Davidson's nu: the propensity to answer "both equally"."""
    log_likelihood: float
    """The maximised log-likelihood."""
    converged: bool
    """Whether the optimiser reached a zero gradient (every component under 1e-5)."""


@dataclass(frozen=True)
class AgentStrength:
    """One agent's place in the ranking."""

    agent: str
    strength: float
    """Centred log-strength of the maximum-likelihood fit."""
    ci_low: float | None
    """Lower bound of the participant-bootstrap percentile interval; ``None`` when the
    intervals are not estimable (see :attr:`Ranking.unidentified_resamples`)."""
    ci_high: float | None
    """Upper bound of that interval, or ``None``."""


@dataclass(frozen=True)
class Ranking:
    """Every agent, strongest first, with the model behind it."""

    agents: tuple[AgentStrength, ...]
    fit: DavidsonFit
    bootstrap: int
    """Bootstrap resamples of participants."""
    confidence: float
    """Level of the intervals."""
    participants: int
    """Participants resampled (each answer counts as its own when participants are
    unknown)."""
    identified: bool = True
    """Whether the maximum-likelihood strengths are finite: every agent must beat (or tie)
    and be beaten by (or tie) the others through some chain of answers. When not, the
    strengths are where the optimiser stopped, not estimates."""
    unidentified_resamples: int = 0
    """Bootstrap resamples without finite strengths (some agent had only wins, only losses
    or no answers), each counted at both ends of the intervals (module docstring)."""
    unlinked: tuple[tuple[str, int], ...] = ()
    """Per agent, the unidentified resamples in which it was outside the largest group of
    agents linked both ways, most often first (agents never outside are not listed)."""

    def __iter__(self) -> Iterator[AgentStrength]:
        return iter(self.agents)

    @property
    def intervals_estimable(self) -> bool:
        """Whether the bootstrap gave finite intervals (every agent's, or none)."""
        return all(a.ci_low is not None for a in self.agents)

    def to_json(self) -> list[dict[str, object]]:
        """The ``"ranking"`` member of ``quixote analyze --json``."""
        return [{"agent": a.agent, "strength": a.strength, "ci_low": a.ci_low,
                 "ci_high": a.ci_high} for a in self.agents]

    def to_frame(self) -> pd.DataFrame:
        """One row per agent, strongest first."""
        return pd.DataFrame(self.to_json())


def pairwise_outcomes(answers: pd.DataFrame, focal: str = "quixote") -> pd.DataFrame:
    """The study's answers as pairwise outcomes from the focal agent's side.

    Each answer compares ``focal`` with its ``comparison`` agent; ``choice`` gives the
    result. When the answers have no ``participant`` column, each answer is its own
    participant.

    Examples
    --------
    >>> answers = pd.DataFrame({"comparison": ["human", "baseline"],
    ...                         "choice": ["both", "quixote"], "participant": ["p1", "p1"]})
    >>> pairwise_outcomes(answers)["result"].tolist()
    ['tie', 'win']
    """
    if "participant" in answers.columns:
        participants = answers["participant"].astype(str).to_numpy()
    else:
        participants = np.array([f"answer {i}" for i in range(len(answers))], dtype=object)
    return pd.DataFrame({
        "agent": focal, "opponent": answers["comparison"].astype(str).to_numpy(),
        "result": answers["choice"].map(_FROM_CHOICE).to_numpy(),
        "participant": participants,
    })


def _check_outcomes(outcomes: pd.DataFrame) -> pd.DataFrame:
    if not isinstance(outcomes, pd.DataFrame):
        raise TypeError(f"expected a DataFrame of pairwise outcomes, got "
                        f"{type(outcomes).__name__}")
    for column in ("agent", "opponent", "result"):
        if column not in outcomes.columns:
            raise ValueError(f"pairwise outcomes lack column {column!r}; expected agent, "
                             "opponent, result (and participant)")
    bad = outcomes.loc[~outcomes["result"].isin(RESULTS), "result"]
    if len(bad):
        raise ValueError(f"unknown result {bad.iloc[0]!r}; expected one of "
                         f"{', '.join(RESULTS)}")
    same = outcomes["agent"] == outcomes["opponent"]
    if same.any():
        raise ValueError(f"agent {outcomes.loc[same, 'agent'].iloc[0]!r} compared with itself")
    if len(outcomes) == 0:
        raise ValueError("no pairwise outcomes to rank the agents by")
    return outcomes


def pair_counts(outcomes: pd.DataFrame, agents: Sequence[str]) -> np.ndarray:
    """Counts per ordered pair: ``counts[i, j, 0]`` wins of i over j, ``[i, j, 1]`` ties.

    Each tie is counted once, at the pair as written (i, j); the fit symmetrises.
    """
    flat = _flat_cells(outcomes, agents)
    m = len(agents)
    return np.bincount(flat, minlength=m * m * 2).astype(float).reshape(m, m, 2)


def _flat_cells(outcomes: pd.DataFrame, agents: Sequence[str]) -> np.ndarray:
    """Per outcome, its cell of the flattened :func:`pair_counts` array."""
    index = {agent: i for i, agent in enumerate(agents)}
    m = len(agents)
    i = outcomes["agent"].map(index).to_numpy(dtype=np.int64)
    j = outcomes["opponent"].map(index).to_numpy(dtype=np.int64)
    result = outcomes["result"].to_numpy()
    loss = result == "loss"
    row, column = np.where(loss, j, i), np.where(loss, i, j)
    return (row * m + column) * 2 + (result == "tie")


def _pairs(counts: np.ndarray) -> tuple[np.ndarray, ...]:
    """Unordered pairs compared at least once: (i, j, wins i, wins j, ties)."""
    m = counts.shape[0]
    i, j = np.triu_indices(m, 1)
    wins_i, wins_j = counts[i, j, 0], counts[j, i, 0]
    ties = counts[i, j, 1] + counts[j, i, 1]
    keep = wins_i + wins_j + ties > 0
    return i[keep], j[keep], wins_i[keep], wins_j[keep], ties[keep]


def _negative_log_likelihood(params: np.ndarray, pairs: tuple[np.ndarray, ...],
                             m: int) -> tuple[float, np.ndarray]:
    """Minus the log-likelihood and its gradient; params = m - 1 free thetas, log nu."""
    i, j, wins_i, wins_j, ties = pairs
    theta = np.append(params[: m - 1], -params[: m - 1].sum())
    log_nu = params[-1]
    a, b = theta[i], theta[j]
    c = log_nu + (a + b) / 2
    top = np.maximum(np.maximum(a, b), c)
    log_d = top + np.log(np.exp(a - top) + np.exp(b - top) + np.exp(c - top))
    n = wins_i + wins_j + ties
    value = np.sum(wins_i * a + wins_j * b + ties * c - n * log_d)
    share_a, share_b, share_c = np.exp(a - log_d), np.exp(b - log_d), np.exp(c - log_d)
    grad_a = wins_i + ties / 2 - n * (share_a + share_c / 2)
    grad_b = wins_j + ties / 2 - n * (share_b + share_c / 2)
    grad_theta = np.bincount(i, grad_a, m) + np.bincount(j, grad_b, m)
    grad = np.append(grad_theta[: m - 1] - grad_theta[m - 1], np.sum(ties - n * share_c))
    return -float(value), -grad


def _linked_both_ways(counts: np.ndarray) -> np.ndarray:
    """``linked[i, j]``: agent i beats or ties j through some chain of answers, and j i."""
    m = counts.shape[0]
    reach = (counts[:, :, 0] + counts[:, :, 1] + counts[:, :, 1].T) > 0
    closure = reach | np.eye(m, dtype=bool)
    for _ in range(m):
        closure = closure | (closure.astype(int) @ closure.astype(int) > 0)
    return closure & closure.T


def _connected(counts: np.ndarray) -> bool:
    """Whether every agent beats or ties, and is beaten or tied by, the others' chain: the
    condition for finite maximum-likelihood strengths (Ford 1957, with ties both ways)."""
    return bool(_linked_both_ways(counts).all())


def _outside_largest_group(counts: np.ndarray) -> np.ndarray:
    """Which agents lie outside the largest group of agents linked both ways."""
    linked = _linked_both_ways(counts)
    return ~linked[np.argmax(linked.sum(axis=1))]


def _percentile_bounds(estimates: np.ndarray, unidentified: int,
                       tail: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Percentile bounds (numpy's linear interpolation) of the resampled strengths (rows)
    with ``unidentified`` more resamples counted below every row for the lower bound and
    above every row for the upper one; ``None`` when a bound would fall among them."""
    if unidentified == 0:
        low, high = np.quantile(estimates, [tail, 1 - tail], axis=0)
        return low, high
    # positions among all resamples, then among the finite ones
    last = estimates.shape[0] + unidentified - 1
    low_at, high_at = tail * last - unidentified, (1 - tail) * last
    finite_last = estimates.shape[0] - 1
    if low_at < 0 or high_at > finite_last:
        return None
    if finite_last == 0:
        return estimates[0], estimates[0]
    low, high = np.quantile(estimates, [low_at / finite_last, high_at / finite_last], axis=0)
    return low, high


def fit_davidson(outcomes: pd.DataFrame, agents: Sequence[str] | None = None,
                 counts: np.ndarray | None = None) -> DavidsonFit:
    """Fit the Davidson model by maximum likelihood.

    Parameters
    ----------
    outcomes
        Pairwise outcomes (see the module docstring).
    agents
        The agents to rank, in order (default: every agent in ``outcomes``, sorted).
    counts
        Precomputed :func:`pair_counts` (for the bootstrap); ``outcomes`` is then unused.

    Examples
    --------
    >>> outcomes = pd.DataFrame({"agent": ["a"] * 6, "opponent": ["b"] * 6,
    ...                          "result": ["win"] * 4 + ["loss", "tie"]})
    >>> fit = fit_davidson(outcomes)
    >>> fit.agents, round(fit.strengths[0] - fit.strengths[1], 4)  # log(4 / 1)
    (('a', 'b'), 1.3863)
    """
    if counts is None:
        outcomes = _check_outcomes(outcomes)
        if agents is None:
            agents = sorted(set(outcomes["agent"]) | set(outcomes["opponent"]))
        counts = pair_counts(outcomes, agents)
    agents = tuple(agents)
    m = len(agents)
    if m < 2:
        raise ValueError(f"a ranking needs at least two agents, got {list(agents)!r}")
    pairs = _pairs(counts)
    ties = float(pairs[4].sum())
    start = np.zeros(m)
    start[-1] = np.log(max(ties, 0.5) / max(float(sum(p.sum() for p in pairs[2:])), 1.0))
    result = optimize.minimize(_negative_log_likelihood, start, args=(pairs, m), jac=True,
                               method="BFGS", options={"maxiter": 1000, "gtol": 1e-8})
    theta = np.append(result.x[: m - 1], -result.x[: m - 1].sum())
    return DavidsonFit(agents=agents, strengths=tuple(float(t) for t in theta),
                       tie_parameter=float(np.exp(result.x[-1])),
                       log_likelihood=-float(result.fun),
                       # BFGS may stop on "precision loss" with the gradient already ~1e-8
                       converged=bool(result.success or np.max(np.abs(result.jac)) < 1e-5))


def rank_agents(outcomes: pd.DataFrame, bootstrap: int = 1000, confidence: float = 0.95,
                seed: int = 0) -> Ranking:
    """The Davidson ranking with participant-bootstrap percentile intervals.

    Each bootstrap study draws as many participants as the study had, with replacement,
    and keeps all of each drawn participant's answers.

    Examples
    --------
    >>> from analysis.paper import paper_counts
    >>> from analysis.tables import answers_from_counts
    >>> ranking = rank_agents(pairwise_outcomes(answers_from_counts(paper_counts())),
    ...                       bootstrap=50)
    >>> [a.agent for a in ranking]
    ['human', 'quixote', 'baseline']
    """
    outcomes = _check_outcomes(outcomes)
    if isinstance(bootstrap, bool) or not isinstance(bootstrap, int) or bootstrap < 1:
        raise ValueError(f"bootstrap must be a positive whole number, got {bootstrap!r}")
    if not isinstance(confidence, float | int) or not 0 < confidence < 1:
        raise ValueError(f"confidence must be between 0 and 1, got {confidence!r}")
    agents = tuple(sorted(set(outcomes["agent"]) | set(outcomes["opponent"])))
    counts = pair_counts(outcomes, agents)
    identified = _connected(counts)
    if not identified:
        warnings.warn(f"the comparisons do not link every agent both ways (agents "
                      f"{', '.join(agents)}): the maximum-likelihood strengths are not "
                      "finite, the ranking's numbers are where the optimiser stopped, and "
                      "its intervals are not estimable", stacklevel=2)
    fit = fit_davidson(outcomes, agents, counts)
    participants = (outcomes["participant"].astype(str).to_numpy()
                    if "participant" in outcomes.columns
                    else np.arange(len(outcomes)).astype(str))
    labels, member = np.unique(participants, return_inverse=True)
    # one row per participant: that participant's counts, flattened
    per_participant = np.zeros((labels.size, counts.size))
    np.add.at(per_participant, (member, _flat_cells(outcomes, agents)), 1.0)
    generator = np.random.default_rng(seed)
    draws = generator.multinomial(labels.size, np.full(labels.size, 1 / labels.size),
                                  size=bootstrap)
    resampled = []
    unlinked = np.zeros(len(agents), dtype=int)
    for weights in draws:
        totals = (weights @ per_participant).reshape(counts.shape)
        if _connected(totals):
            resampled.append(fit_davidson(outcomes, agents, totals).strengths)
        else:
            unlinked += _outside_largest_group(totals)
    unidentified = bootstrap - len(resampled)
    tail = (1 - confidence) / 2
    bounds = (None if not resampled
              else _percentile_bounds(np.array(resampled), unidentified, tail))
    if identified and unidentified:
        _warn_unidentified(agents, counts, unlinked, unidentified, bootstrap, confidence,
                           estimable=bounds is not None)
    low, high = bounds if bounds is not None else ([None] * len(agents),) * 2
    strengths = [AgentStrength(agent=a, strength=s, ci_low=None if lo is None else float(lo),
                               ci_high=None if hi is None else float(hi))
                 for a, s, lo, hi in zip(agents, fit.strengths, low, high, strict=True)]
    strengths.sort(key=lambda a: -a.strength)
    order = np.argsort(-unlinked, kind="stable")
    return Ranking(agents=tuple(strengths), fit=fit, bootstrap=bootstrap,
                   confidence=float(confidence), participants=int(labels.size),
                   identified=identified, unidentified_resamples=int(unidentified),
                   unlinked=tuple((agents[i], int(unlinked[i])) for i in order
                                  if unlinked[i]))


def _warn_unidentified(agents: Sequence[str], counts: np.ndarray, unlinked: np.ndarray,
                       unidentified: int, bootstrap: int, confidence: float,
                       estimable: bool) -> None:
    """Say how many resamples had no finite strengths, which agent was most often the
    cause, and what that did to the intervals."""
    worst = int(np.argmax(unlinked))
    answers = int(counts[worst].sum() + counts[:, worst].sum())
    what = (f"in {unidentified} of {bootstrap} participant-bootstrap resamples "
            f"({unidentified / bootstrap:.0%}) some agent had only wins, only losses or no "
            f"answers, so they have no finite strengths (most often {agents[worst]}, with "
            f"{answers} answers in all, unlinked in {int(unlinked[worst])} of them)")
    if estimable:
        warnings.warn(f"{what}: each is counted at both ends of the {confidence:.0%} "
                      "intervals, which are wider for it", stacklevel=3)
    else:
        warnings.warn(f"{what}: more than the {(1 - confidence) / 2:.1%} a {confidence:.0%} "
                      "interval leaves beyond each end, so the ranking's intervals are not "
                      f"estimable; gather more answers against {agents[worst]} or leave it "
                      "out", stacklevel=3)
