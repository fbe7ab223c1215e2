"""Figures: per comparison, the three answer shares per condition with their simultaneous
intervals.

Plotting functions take ``ax=None`` (a new figure is made, without pyplot's global state) and
return the axes; they never show anything. :func:`save_figure` writes PNG and SVG.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from analysis.answers_schema import CHOICES, CONDITIONS
from analysis.family_of_tests import ChoiceTests
from analysis.ranking import Ranking
from analysis.tables import AGENT_NAMES, agent_name

__all__ = ["CHOICE_COLOURS", "plot_ranking", "plot_shares", "save_figure"]

CHOICE_COLOURS = {"quixote": "#1b9e77", "other": "#d95f02", "both": "#7570b3"}
"""One colour per answer, the same in every figure."""

FIGURE_FORMATS = ("png", "svg")


def plot_shares(tests: ChoiceTests, comparison: str, ax: Axes | None = None) -> Axes:
    """Bar chart of the Quixote / other / both shares per condition for one comparison.

    Each bar carries its Goodman simultaneous interval as an error bar; a dashed line marks
    the uniform share 1/3 of the null hypothesis. Conditions without answers are left empty.

    Parameters
    ----------
    tests
        The family of tests (:func:`analysis.family_of_tests.choice_tests`).
    comparison
        ``baseline``, ``human`` or any further comparison agent of the tests.
    ax
        Axes to draw on; a new figure's when ``None``.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> from analysis.family_of_tests import choice_tests
    >>> from analysis.paper import paper_counts
    >>> ax = plot_shares(choice_tests(paper_counts()), "human")
    >>> len(ax.patches)
    9
    """
    known = tuple(dict.fromkeys(t.comparison for t in tests))
    if comparison not in known:
        raise ValueError(f"unknown comparison {comparison!r}; expected one of "
                         f"{', '.join(known)}")
    if ax is None:
        ax = Figure(figsize=(6.4, 4.0), layout="constrained").subplots()
    present = [t for t in tests if t.comparison == comparison]
    conditions = [c for c in CONDITIONS if any(t.condition == c for t in present)]
    positions = np.arange(len(conditions))
    width = 0.26
    for offset, choice in enumerate(CHOICES):
        intervals = [next(i for i in tests.get(comparison, c).intervals if i.category == choice)
                     for c in conditions]
        shares = np.array([i.share for i in intervals])
        errors = np.array([[i.share - i.low for i in intervals],
                           [i.high - i.share for i in intervals]])
        label = agent_name(comparison) if choice == "other" else AGENT_NAMES[choice]
        ax.bar(positions + (offset - 1) * width, shares, width, yerr=errors, capsize=3,
               color=CHOICE_COLOURS[choice], label=label,
               error_kw={"elinewidth": 1, "ecolor": "black"})
    ax.axhline(1 / len(CHOICES), color="grey", linestyle="--", linewidth=1,
               label="uniform (1/3)")
    ax.set_xticks(positions, [f"{c} (n={tests.get(comparison, c).chisquare.n})"
                              for c in conditions])
    ax.set_ylim(0, 1.12)
    ax.set_yticks(np.linspace(0, 1, 6))
    ax.set_ylabel("share of answers")
    ax.set_title(f"Quixote vs {agent_name(comparison)}: which acted more humanlike "
                 f"({tests.confidence:.0%} simultaneous intervals)", fontsize="medium")
    ax.legend(loc="upper center", ncols=4, fontsize="small", frameon=False)
    return ax


def plot_ranking(ranking: Ranking, ax: Axes | None = None) -> Axes:
    """Every agent's Davidson log-strength with its participant-bootstrap interval.

    One row per agent, strongest at the top; a dotted line marks the average agent (0).
    Intervals that are not estimable (:attr:`analysis.ranking.Ranking.intervals_estimable`)
    are not drawn, and the title says so.

    Examples
    --------
    >>> from analysis.paper import paper_counts
    >>> from analysis.ranking import pairwise_outcomes, rank_agents
    >>> from analysis.tables import answers_from_counts
    >>> outcomes = pairwise_outcomes(answers_from_counts(paper_counts()))
    >>> ax = plot_ranking(rank_agents(outcomes, bootstrap=20))
    >>> [label.get_text() for label in ax.get_yticklabels()]
    ['Baseline', 'Quixote', 'Human']
    """
    agents = list(ranking)[::-1]
    if ax is None:
        ax = Figure(figsize=(6.4, 0.6 + 0.5 * len(agents)), layout="constrained").subplots()
    rows = np.arange(len(agents))
    strengths = np.array([a.strength for a in agents])
    colours = [CHOICE_COLOURS["quixote"] if a.agent == "quixote" else "#444444" for a in agents]
    if ranking.intervals_estimable:
        errors = np.array([[a.strength - a.ci_low for a in agents],
                           [a.ci_high - a.strength for a in agents]])
        ax.errorbar(strengths, rows, xerr=errors, fmt="none", ecolor="black", elinewidth=1,
                    capsize=3)
        intervals = f"{ranking.confidence:.0%} intervals"
    else:
        intervals = "intervals not estimable"
    ax.scatter(strengths, rows, color=colours, zorder=3)
    ax.axvline(0, color="grey", linestyle=":", linewidth=1)
    ax.set_yticks(rows, [agent_name(a.agent) for a in agents])
    ax.set_ylim(-0.6, len(agents) - 0.4)
    ax.set_xlabel("log-strength (Davidson model; 0 = the average agent)")
    ax.set_title(f"Ranking of the agents ({intervals}, {ranking.bootstrap} bootstraps of "
                 "participants)", fontsize="medium")
    return ax


def save_figure(figure: Figure, stem: str | Path) -> list[Path]:
    """Write ``figure`` as ``<stem>.png`` and ``<stem>.svg``; return the paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    for extension in FIGURE_FORMATS:
        path = stem.with_suffix(f".{extension}")
        figure.savefig(path, dpi=150 if extension == "png" else "figure")
        paths.append(path)
    return paths
