"""Participant-level tests: exact sign flips against enumeration, and a simulation showing
the false-positive rate holds when participants have their own leanings."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from analysis import participant_tests

STUDIES = 1000
PARTICIPANTS = 70
# at 5% and 1000 studies the rejection count has a binomial standard error of
# sqrt(0.05 * 0.95 / 1000) = 0.0069; 3 of them either side is a band the right test leaves
# with probability 0.3%
BAND = 3 * math.sqrt(0.05 * 0.95 / STUDIES)


def test_exact_sign_flips_match_enumeration():
    differences = np.array([2, -1, 1, 3, 0, 1, -2, 1])
    pvalue, method = participant_tests.sign_flip_pvalue(differences, permutations=10_000)
    nonzero = differences[differences != 0]
    observed = abs(nonzero.sum())
    flips = [abs(sum(s * d for s, d in zip(signs, nonzero, strict=True))) >= observed
             for signs in itertools.product((-1, 1), repeat=nonzero.size)]
    assert method == "exact" and pvalue == pytest.approx(np.mean(flips), rel=1e-12)
    # one answer each: the sign-flip test is the two-sided exact binomial test
    ones = np.array([1] * 9 + [-1] * 3)
    assert participant_tests.sign_flip_pvalue(ones, 10_000)[0] == pytest.approx(
        stats.binomtest(9, 12).pvalue, rel=1e-12)


def test_random_flips_approximate_the_exact_pvalue():
    differences = np.array([1, 2, 1, -1, 3, 1, 1, 2, -1, 1, 1, 2, 1, 1, -2, 1, 1, 2])
    exact, _ = participant_tests.sign_flip_pvalue(differences, permutations=2 ** 18)
    approximate, method = participant_tests.sign_flip_pvalue(differences, 20_000, rng=4)
    assert method == "20000 random flips"
    assert abs(approximate - exact) < 4 * math.sqrt(exact * (1 - exact) / 20_000) + 1e-4


def hand_written_sign_flip_pvalue(differences, permutations, rng):
    """The sign-flip test as this project wrote it before it used scipy's permutation_test."""
    values = np.asarray(differences, dtype=float)
    values = values[values != 0]
    if values.size == 0:
        return 1.0, "exact"
    observed = abs(values.sum())
    slack = 1e-9 * max(1.0, float(np.abs(values).sum()))
    m = values.size
    if m <= 62 and 2 ** m <= permutations:
        codes = np.arange(2 ** m, dtype=np.int64)[:, None] >> np.arange(m)
        signs = 1 - 2 * (codes & 1)
        return float(np.mean(np.abs(signs @ values) >= observed - slack)), "exact"
    generator = np.random.default_rng(rng)
    hits = 0
    for start in range(0, permutations, 4096):
        size = min(4096, permutations - start)
        signs = generator.choice(np.array([-1.0, 1.0]), size=(size, m))
        hits += int(np.sum(np.abs(signs @ values) >= observed - slack))
    return (1 + hits) / (1 + permutations), f"{permutations} random flips"


@pytest.mark.parametrize("comparison", ["baseline", "human"])
def test_scipy_s_permutation_test_gives_the_hand_written_flips(rows, comparison):
    """On the paper's answers (one participant's d each, per comparison): the same exact
    p-values to 1e-12 on every prefix small enough to enumerate, and random flips that
    agree within their Monte Carlo error on the whole."""
    answers = pd.DataFrame(rows)
    answers = answers[(answers["preview"] == "false") & (answers["comparison"] == comparison)]
    per = answers.assign(d=(answers["choice"] == "quixote").astype(int)
                         - (answers["choice"] == "other").astype(int))
    differences = per.groupby(["condition", "participant"])["d"].sum().to_numpy()
    assert len(differences) > 40 and np.count_nonzero(differences) > 14
    for size in range(1, 40):
        prefix = differences[:size]
        new = participant_tests.sign_flip_pvalue(prefix, 10_000)
        old = hand_written_sign_flip_pvalue(prefix, 10_000, 0)
        assert new[1] == old[1]
        if new[1] == "exact":
            assert new[0] == pytest.approx(old[0], rel=1e-12, abs=1e-15)
    new, method = participant_tests.sign_flip_pvalue(differences, 20_000, rng=3)
    old, _ = hand_written_sign_flip_pvalue(differences, 20_000, 3)
    assert method == "20000 random flips"
    assert abs(new - old) < 4 * math.sqrt(2 * old * (1 - old) / 20_000) + 2e-4


def leaning_studies(correlation: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Per study and participant: answers choosing the first and the second replay, of three.

    Each participant's chance of picking the first replay is their own, drawn from
    Beta(a, a) with mean 1/2 (no order effect on average); the intra-participant
    correlation of their answers is 1 / (2a + 1). A quarter of the answers are 'both'.
    """
    rng = np.random.default_rng(seed)
    a = (1 - correlation) / (2 * correlation)
    leaning = rng.beta(a, a, size=(STUDIES, PARTICIPANTS, 1))
    sided = rng.random((STUDIES, PARTICIPANTS, 3)) < 0.75
    first = rng.random((STUDIES, PARTICIPANTS, 3)) < leaning
    return (sided & first).sum(axis=2), (sided & ~first).sum(axis=2)


@pytest.mark.parametrize("correlation", [0.2, 0.42])
def test_participant_level_test_holds_5_percent_where_pooling_answers_does_not(correlation):
    chose_first, chose_second = leaning_studies(correlation, seed=2024)
    rng = np.random.default_rng(5)
    by_participant = np.mean([
        participant_tests.sign_flip_pvalue(f - s, permutations=400, rng=rng)[0] < 0.05
        for f, s in zip(chose_first, chose_second, strict=True)])
    assert abs(by_participant - 0.05) < BAND
    # the answers-pooled binomial test (the order-effect check's) on the same studies
    pooled = np.mean([stats.binomtest(int(f.sum()), int(f.sum() + s.sum())).pvalue < 0.05
                      for f, s in zip(chose_first, chose_second, strict=True)])
    assert pooled > 0.05 + BAND


def answers_of(leaning_first: list[float], seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for p, lean in enumerate(leaning_first):
        for condition in ("C1", "C2", "C3"):
            position = int(rng.integers(1, 3))
            button = "first" if rng.random() < lean else "second"
            choice = {(1, "first"): "quixote", (1, "second"): "other",
                      (2, "first"): "other", (2, "second"): "quixote"}[(position, button)]
            rows.append({"participant": f"p{p}", "condition": condition,
                         "comparison": "baseline" if p % 2 else "human", "answer": button,
                         "quixote_position": position, "choice": choice, "preview": False})
    return pd.DataFrame(rows)


def test_the_public_tests_read_answers_per_participant():
    answers = answers_of([0.9] * 30, seed=1)
    order = participant_tests.participant_order_effect(answers, permutations=2000)
    assert order.participants == 30 and order.for_count + order.against_count == 90
    assert order.pvalue < 0.01
    preference = participant_tests.participant_preference(answers, "human", 2000)
    assert preference.participants == 15
    assert preference.for_count + preference.against_count == 45
    no_sides = answers.assign(answer=None, quixote_position=pd.NA)
    skipped = participant_tests.participant_order_effect(no_sides)
    assert skipped.pvalue is None and "positions unknown" in skipped.skipped
