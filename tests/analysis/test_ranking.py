"""The Davidson ranking against two independent fits (Davidson's own fixed-point iteration
and statsmodels' generic maximum likelihood) and against simulated studies whose strengths
are known."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest
from statsmodels.base.model import GenericLikelihoodModel

from analysis import paper, ranking
from analysis.tables import answers_from_counts

AGENTS = ("baseline", "human", "human-played", "locality", "quixote")


def simulate(strengths: dict[str, float], tie: float, per_pair: int, seed: int,
             answers_per_participant: int = 1) -> pd.DataFrame:
    """Answers of every pair of agents from a known Davidson model."""
    rng = np.random.default_rng(seed)
    rows = []
    for a, b in itertools.combinations(sorted(strengths), 2):
        pa, pb = np.exp(strengths[a]), np.exp(strengths[b])
        tied = tie * np.sqrt(pa * pb)
        probabilities = np.array([pa, pb, tied]) / (pa + pb + tied)
        for k in rng.choice(3, size=per_pair, p=probabilities):
            rows.append((a, b, ranking.RESULTS[k]))
    frame = pd.DataFrame(rows, columns=["agent", "opponent", "result"])
    frame["participant"] = [f"p{i // answers_per_participant}" for i in range(len(frame))]
    return frame


def davidson_fixed_point(counts: np.ndarray, iterations: int = 20000) -> tuple[np.ndarray, float]:
    """Davidson's (1970) iteration of his likelihood equations, written independently:
    pi_i = (W_i + T_i / 2) / sum_j n_ij (1 + nu sqrt(pi_j / pi_i) / 2) / D_ij and
    nu = T / sum_{i<j} n_ij sqrt(pi_i pi_j) / D_ij."""
    m = counts.shape[0]
    wins = counts[:, :, 0]
    ties = counts[:, :, 1] + counts[:, :, 1].T
    games = wins + wins.T + ties
    pi, nu = np.ones(m), 1.0
    for _ in range(iterations):
        root = np.sqrt(np.outer(pi, pi))
        d = pi[:, None] + pi[None, :] + nu * root
        score = wins.sum(axis=1) + ties.sum(axis=1) / 2
        denominator = (games * (1 + nu * np.sqrt(pi[None, :] / pi[:, None]) / 2) / d).sum(axis=1)
        pi = score / denominator
        pi /= np.exp(np.log(pi).mean())
        root = np.sqrt(np.outer(pi, pi))
        d = pi[:, None] + pi[None, :] + nu * root
        nu = np.triu(ties, 1).sum() / np.triu(games * root / d, 1).sum()
    return np.log(pi), nu


class DavidsonLikelihood(GenericLikelihoodModel):
    """The Davidson model as statsmodels' generic likelihood, one observation per answer."""

    def __init__(self, pairs: np.ndarray, results: np.ndarray, m: int) -> None:
        # exog is unused by the likelihood; m full-rank columns tell statsmodels there are
        # m parameters
        design = np.random.default_rng(0).normal(size=(len(pairs), m))
        super().__init__(endog=results.astype(float), exog=design)
        self.pairs, self.results, self.m = pairs, results, m

    def loglikeobs(self, params):
        theta = np.append(params[: self.m - 1], -params[: self.m - 1].sum())
        a, b = theta[self.pairs[:, 0]], theta[self.pairs[:, 1]]
        c = params[-1] + (a + b) / 2
        log_d = np.logaddexp(np.logaddexp(a, b), c)
        chosen = np.choose(self.results, [a, b, c])
        return chosen - log_d


# statsmodels counts a model without a constant one degree of freedom short and says so
@pytest.mark.filterwarnings("ignore:df_model . k_constant . k_extra differs:UserWarning")
def test_fit_agrees_with_the_fixed_point_iteration_and_statsmodels():
    truth = {"baseline": -1.0, "human": 0.8, "human-played": 0.5, "locality": 0.1,
             "quixote": 0.3}
    outcomes = simulate(truth, tie=0.6, per_pair=60, seed=3)
    fit = ranking.fit_davidson(outcomes)
    assert fit.agents == AGENTS and fit.converged
    counts = ranking.pair_counts(outcomes, fit.agents)
    theta, nu = davidson_fixed_point(counts)
    assert np.asarray(fit.strengths) == pytest.approx(theta, abs=1e-5)
    assert fit.tie_parameter == pytest.approx(nu, rel=1e-5)
    index = {a: i for i, a in enumerate(fit.agents)}
    pairs = np.column_stack([outcomes["agent"].map(index), outcomes["opponent"].map(index)])
    results = outcomes["result"].map({"win": 0, "loss": 1, "tie": 2}).to_numpy()
    model = DavidsonLikelihood(pairs, results, len(AGENTS))
    reference = model.fit(start_params=np.zeros(len(AGENTS)), method="bfgs", maxiter=2000,
                          disp=False)
    free = reference.params
    assert np.asarray(fit.strengths) == pytest.approx(
        np.append(free[:-1], -free[:-1].sum()), abs=1e-4)
    assert fit.tie_parameter == pytest.approx(np.exp(free[-1]), rel=1e-4)
    assert fit.log_likelihood == pytest.approx(model.loglike(free), abs=1e-6)


def test_simulated_studies_recover_known_strengths():
    truth = {"baseline": -1.2, "human": 0.9, "locality": 0.0, "quixote": 0.3}
    outcomes = simulate(truth, tie=0.8, per_pair=1500, seed=7)
    fit = ranking.fit_davidson(outcomes)
    centred = np.array([truth[a] for a in fit.agents])
    centred -= centred.mean()
    # about 9,000 answers: standard errors of the log-strengths are about 0.03
    assert np.asarray(fit.strengths) == pytest.approx(centred, abs=0.12)
    assert fit.tie_parameter == pytest.approx(0.8, abs=0.08)


def test_the_papers_counts_rank_human_quixote_baseline():
    outcomes = ranking.pairwise_outcomes(answers_from_counts(paper.paper_counts()))
    result = ranking.rank_agents(outcomes, bootstrap=200, seed=1)
    assert [a.agent for a in result] == ["human", "quixote", "baseline"]
    assert all(a.ci_low < a.strength < a.ci_high for a in result)
    assert sum(a.strength for a in result) == pytest.approx(0, abs=1e-9)
    # Quixote's decisive answers: 74 of 94 against the baseline, 14 of 56 against the human;
    # with no direct human-baseline answers the strengths come through Quixote alone
    assert result.participants == 199


def test_the_bootstrap_resamples_participants_not_answers():
    truth = {"baseline": -0.5, "human": 0.5, "quixote": 0.0}
    base = simulate(truth, tie=0.5, per_pair=40, seed=11)
    # each participant gives ten identical answers: ten times the answers, no more evidence
    repeated = base.loc[base.index.repeat(10)].reset_index(drop=True)
    one_each = ranking.rank_agents(base, bootstrap=150, seed=2)
    clustered = ranking.rank_agents(repeated, bootstrap=150, seed=2)
    naive = ranking.rank_agents(repeated.drop(columns="participant"), bootstrap=150, seed=2)
    width = {name: np.mean([a.ci_high - a.ci_low for a in r])
             for name, r in (("one", one_each), ("clustered", clustered), ("naive", naive))}
    assert width["clustered"] == pytest.approx(width["one"], rel=0.2)
    assert width["naive"] < 0.5 * width["clustered"]


def test_bad_outcomes_are_refused():
    frame = pd.DataFrame({"agent": ["a"], "opponent": ["b"], "result": ["draw"]})
    with pytest.raises(ValueError, match="unknown result 'draw'; expected one of win, loss, tie"):
        ranking.fit_davidson(frame)
    with pytest.raises(ValueError, match="agent 'a' compared with itself"):
        ranking.fit_davidson(frame.assign(opponent="a", result="win"))
    with pytest.raises(ValueError, match="bootstrap must be a positive whole number"):
        ranking.rank_agents(frame.assign(result="win"), bootstrap=0)
    with pytest.warns(UserWarning, match="do not link every agent both ways"):
        unidentified = ranking.rank_agents(frame.assign(result="win"), bootstrap=5)
    assert not unidentified.identified
    assert ranking.rank_agents(frame.assign(result="tie"), bootstrap=5).identified


def two_answer_agent(base: pd.DataFrame) -> pd.DataFrame:
    """``base`` plus an agent with two answers against Quixote, a win and a loss, by two
    participants of its own: linked both ways in the data, but a bootstrap resample holds
    both answers only when it draws both participants."""
    extra = pd.DataFrame({"agent": ["quixote", "quixote"], "opponent": ["locality"] * 2,
                          "result": ["win", "loss"], "participant": ["x1", "x2"]})
    return pd.concat([base, extra], ignore_index=True)


def test_intervals_that_cannot_be_estimated_are_said_so_not_stretched():
    truth = {"baseline": -0.8, "human": 0.6, "quixote": 0.0}
    outcomes = two_answer_agent(simulate(truth, tie=0.5, per_pair=60, seed=5))
    bootstrap = 300
    with pytest.warns(UserWarning, match=r"resamples \(\d+%\) some agent had only wins, only "
                                         r"losses or no answers.*most often locality, with 2 "
                                         r"answers in all.*intervals are not estimable"):
        result = ranking.rank_agents(outcomes, bootstrap=bootstrap, seed=4)
    assert result.identified and not result.intervals_estimable
    assert all(a.ci_low is None and a.ci_high is None for a in result)
    assert result.unlinked[0][0] == "locality"
    # a resample lacks one of the two participants with probability
    # 1 - P(both drawn) = 2 (1 - 1/N)^N - (1 - 2/N)^N; every such resample is counted
    n = outcomes["participant"].nunique()
    share = 2 * (1 - 1 / n) ** n - (1 - 2 / n) ** n
    spread = 4 * np.sqrt(share * (1 - share) / bootstrap)
    assert abs(result.unidentified_resamples / bootstrap - share) < spread
    assert [r["ci_low"] for r in result.to_json()] == [None] * 4


def test_a_few_unidentified_resamples_are_counted_at_both_ends_of_the_interval():
    rng = np.random.default_rng(0)
    finite = rng.normal(size=(990, 3))
    tail = 0.025
    low, high = ranking._percentile_bounds(finite, 10, tail)
    # numpy's own percentile over the 1,000 resamples, the 10 counted as -1e300 for the
    # lower bound and +1e300 for the upper
    below = np.vstack([np.full((10, 3), -1e300), finite])
    above = np.vstack([finite, np.full((10, 3), 1e300)])
    assert low == pytest.approx(np.quantile(below, tail, axis=0), rel=1e-12)
    assert high == pytest.approx(np.quantile(above, 1 - tail, axis=0), rel=1e-12)
    plain_low, plain_high = ranking._percentile_bounds(finite, 0, tail)
    assert np.all(low < plain_low) and np.all(high > plain_high)
    assert np.array_equal(plain_low, np.quantile(finite, tail, axis=0))
    # 24 of 1,000 still leave the 2.5% bound among the finite resamples; 25 do not
    assert ranking._percentile_bounds(finite[:976], 24, tail) is not None
    assert ranking._percentile_bounds(finite[:975], 25, tail) is None
