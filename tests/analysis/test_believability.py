"""The believability measure: shares and mean distances, and bootstrap intervals over
players cross-checked against scipy's percentile bootstrap."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy import stats

from agents.errands import normalised_edit_distance
from analysis.believability import believability, plot_believability


def plays_of(sequences, condition="C1"):
    return [SimpleNamespace(player=f"p{i}", condition=condition, errands=tuple(s), home=True)
            for i, s in enumerate(sequences)]


def test_intervals_agree_with_scipys_percentile_bootstrap():
    rng = np.random.default_rng(7)
    pool = [("a", "b", "c"), ("a", "c", "b"), ("a", "b"), ("b", "a", "c", "d")]
    sequences = [pool[i] for i in rng.choice(len(pool), size=60, p=[0.5, 0.2, 0.2, 0.1])]
    plays = plays_of(sequences)
    mine = ("a", "b", "c")
    (result,) = believability("x", {"C1": mine}, plays, resamples=20_000, seed=1)
    same = np.array([s == mine for s in sequences], dtype=float)
    distance = np.array([normalised_edit_distance(mine, s) for s in sequences])
    assert result.same == pytest.approx(same.mean())
    assert result.distance == pytest.approx(distance.mean())
    for values, low, high in ((same, result.same_low, result.same_high),
                              (distance, result.distance_low, result.distance_high)):
        reference = stats.bootstrap((values,), np.mean, method="percentile",
                                    n_resamples=20_000, random_state=2).confidence_interval
        assert low == pytest.approx(reference.low, abs=0.02)
        assert high == pytest.approx(reference.high, abs=0.02)


def test_players_are_resampled_whole_and_unfinished_plays_do_not_count():
    plays = plays_of([("a",), ("b",)]) + [
        SimpleNamespace(player="p0", condition="C1", errands=("a",), home=True),
        SimpleNamespace(player="p5", condition="C1", errands=("z",), home=False)]
    (result,) = believability("x", {"C1": ("a",)}, plays, resamples=200)
    assert (result.plays, result.players, result.same) == (3, 2, pytest.approx(2 / 3))
    # drawn twice, p0 gives 1; p1 twice gives 0: the interval spans exactly [0, 1]
    assert (result.same_low, result.same_high) == (0.0, 1.0)
    assert believability("x", {"C2": ("a",)}, plays) == []


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="resamples 0 is not valid"):
        believability("x", {}, [], resamples=0)
    with pytest.raises(ValueError, match="level 1.5 is not valid"):
        believability("x", {}, [], level=1.5)


def test_the_figure_draws_every_agent():
    plays = plays_of([("a",), ("a", "b")]) + plays_of([("c",)], "C2")
    results = (believability("one", {"C1": ("a",), "C2": ("c",)}, plays, resamples=50)
               + believability("two", {"C1": ("b",), "C2": ("d",)}, plays, resamples=50))
    axes = plot_believability(results)
    assert [t.get_text() for t in axes[0].get_xticklabels()] == ["C1", "C2"]
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["one", "two"]
    assert len(axes[1].lines) >= 2
