"""The paper's Tables 1-3, as tidy DataFrames, from answers or from counts.

Everything starts from the tidy *counts* frame: one row per comparison x condition x choice,
columns ``comparison``, ``condition``, ``choice``, ``count``, with every combination present
(zeros included) in the schema's order: 18 for the paper's two comparisons, 9 more for each
further comparison agent the answers name (:func:`analysis.answers_schema.study_comparisons`
gives their order; :func:`comparisons_of` reads it back). :func:`count_choices` makes it
from validated answers; :func:`analysis.paper.paper_counts` reads the paper's.

- Table 1: responses per comparison x condition (:func:`table1`).
- Table 2: Quixote / baseline / both per condition, against the baseline (:func:`table2`).
- Table 3: Quixote / human / both per condition, against the human agent (:func:`table3`).

The tables are tidy (one row per cell); :func:`as_printed` lays one out as the paper prints it.
"""

from __future__ import annotations

import pandas as pd

from analysis.answers_schema import (
    CHOICES,
    CONDITIONS,
    comparison_agent_expected,
    is_comparison_agent,
    study_comparisons,
)
from analysis.loading import without_preview

__all__ = [
    "AGENT_NAMES",
    "agent_name",
    "answers_from_counts",
    "as_printed",
    "check_counts",
    "choice_table",
    "comparisons_of",
    "count_choices",
    "table1",
    "table2",
    "table3",
]

AGENT_NAMES = {"quixote": "Quixote", "baseline": "Baseline", "human": "Human", "both": "Both"}
"""How tables and reports name the agents and the ``both`` answer."""


def agent_name(agent: str) -> str:
    """The agent's name in tables: :data:`AGENT_NAMES`, else its id in title case.

    Examples
    --------
    >>> agent_name("human"), agent_name("human-played")
    ('Human', 'Human Played')
    """
    return AGENT_NAMES.get(agent, agent.replace("-", " ").replace("_", " ").title())

COUNT_COLUMNS = ("comparison", "condition", "choice", "count")


def count_choices(answers: pd.DataFrame) -> pd.DataFrame:
    """Count the answers that count (preview ones left out) per comparison, condition, choice.

    Parameters
    ----------
    answers
        Validated answers (:func:`analysis.loading.validate_answers`).

    Returns
    -------
    pandas.DataFrame
        The tidy counts frame described in the module docstring.

    Examples
    --------
    >>> answers = pd.DataFrame({"comparison": ["human", "human"], "condition": ["C2", "C2"],
    ...                         "choice": ["both", "other"], "preview": [False, True]})
    >>> counts = count_choices(answers)
    >>> int(counts["count"].sum()), len(counts)
    (1, 18)
    """
    counted = without_preview(answers)
    grid = pd.MultiIndex.from_product([study_comparisons(counted["comparison"].dropna()),
                                       CONDITIONS, CHOICES],
                                      names=list(COUNT_COLUMNS[:3]))
    sizes = counted.groupby(list(COUNT_COLUMNS[:3])).size()
    return (sizes.reindex(grid, fill_value=0).astype("int64").rename("count").reset_index())


def answers_from_counts(counts: pd.DataFrame) -> pd.DataFrame:
    """One row per counted answer (comparison, condition, choice), the inverse of
    :func:`count_choices`; the button and Quixote's position are unknown (empty).

    Examples
    --------
    >>> from analysis.paper import paper_counts
    >>> len(answers_from_counts(paper_counts()))
    199
    """
    counts = check_counts(counts)
    rows = counts.loc[counts.index.repeat(counts["count"]), ["comparison", "condition", "choice"]]
    rows = rows.reset_index(drop=True)
    return rows.assign(answer=pd.Series([None] * len(rows), dtype=object),
                       quixote_position=pd.array([pd.NA] * len(rows), dtype="Int64"),
                       preview=False)


def check_counts(counts: pd.DataFrame) -> pd.DataFrame:
    """Return ``counts`` in canonical order after checking it is a full tidy counts frame."""
    if not isinstance(counts, pd.DataFrame):
        raise TypeError(f"expected a pandas DataFrame of counts, got {type(counts).__name__}")
    missing = [c for c in COUNT_COLUMNS if c not in counts.columns]
    if missing:
        raise ValueError(f"counts lack column {missing[0]!r}; expected columns "
                         f"{', '.join(COUNT_COLUMNS)}")
    bad = counts.loc[~counts["comparison"].map(is_comparison_agent).astype(bool), "comparison"]
    if len(bad):
        raise ValueError(f"unknown comparison {bad.iloc[0]!r} in counts; expected one of "
                         f"{comparison_agent_expected()}")
    for name, allowed in zip(COUNT_COLUMNS[1:3], (CONDITIONS, CHOICES), strict=True):
        bad = counts.loc[~counts[name].isin(allowed), name]
        if len(bad):
            raise ValueError(f"unknown {name} {bad.iloc[0]!r} in counts; expected one of "
                             f"{', '.join(allowed)}")
    values = pd.to_numeric(counts["count"], errors="coerce")
    bad = counts.loc[values.isna() | (values < 0) | (values % 1 != 0), "count"]
    if len(bad):
        raise ValueError(f"count {bad.iloc[0]!r} is not a non-negative whole number")
    keys = list(COUNT_COLUMNS[:3])
    if counts.duplicated(subset=keys).any():
        row = counts[counts.duplicated(subset=keys)].iloc[0]
        raise ValueError(f"counts list {row['comparison']} {row['condition']} "
                         f"{row['choice']} twice; expected one row per combination")
    grid = pd.MultiIndex.from_product([study_comparisons(counts["comparison"]), CONDITIONS,
                                       CHOICES], names=keys)
    tidy = counts.assign(count=values.astype("int64")).set_index(keys)["count"]
    return tidy.reindex(grid, fill_value=0).reset_index()


def comparisons_of(counts: pd.DataFrame) -> tuple[str, ...]:
    """The comparison agents of a tidy counts frame, in its order: the paper's two, then
    any further agent of the study, sorted.

    Examples
    --------
    >>> from analysis.paper import paper_counts
    >>> comparisons_of(paper_counts())
    ('baseline', 'human')
    """
    return tuple(dict.fromkeys(check_counts(counts)["comparison"]))


def table1(counts: pd.DataFrame) -> pd.DataFrame:
    """Table 1: responses per comparison and condition (columns comparison, condition,
    responses).

    Examples
    --------
    >>> from analysis.paper import paper_counts
    >>> table1(paper_counts()).query("comparison == 'baseline'")["responses"].tolist()
    [32, 42, 34]
    """
    counts = check_counts(counts)
    grouped = counts.groupby(["comparison", "condition"], sort=False)["count"].sum()
    return grouped.rename("responses").reset_index()


def choice_table(counts: pd.DataFrame, comparison: str) -> pd.DataFrame:
    """Choices per condition against one comparison agent (columns condition, choice, count).

    Examples
    --------
    >>> from analysis.paper import paper_counts
    >>> choice_table(paper_counts(), "human").query("condition == 'C1'")["count"].tolist()
    [3, 9, 21]
    """
    counts = check_counts(counts)
    known = comparisons_of(counts)
    if comparison not in known:
        raise ValueError(f"unknown comparison {comparison!r}; expected one of "
                         f"{', '.join(known)}")
    chosen = counts[counts["comparison"] == comparison]
    return chosen[["condition", "choice", "count"]].reset_index(drop=True)


def table2(counts: pd.DataFrame) -> pd.DataFrame:
    """Table 2: Quixote against the baseline agent (see :func:`choice_table`)."""
    return choice_table(counts, "baseline")


def table3(counts: pd.DataFrame) -> pd.DataFrame:
    """Table 3: Quixote against the human agent (see :func:`choice_table`)."""
    return choice_table(counts, "human")


def as_printed(table: pd.DataFrame, comparison: str | None = None) -> pd.DataFrame:
    """Lay a tidy Table 1, 2 or 3 out as the paper prints it (one row per line of the table).

    Table 1 gets rows ``Quixote vs Human`` / ``Quixote vs Baseline`` and columns C1-C3;
    Tables 2-3 (pass their ``comparison``) get rows ``Condition 1-3`` and columns
    Quixote / <other agent> / Both.
    """
    if "responses" in table.columns:
        wide = table.pivot(index="comparison", columns="condition", values="responses")
        # the paper's order (human first), then any further comparison agents
        present = list(dict.fromkeys(table["comparison"]))
        rows = [c for c in ("human", "baseline") if c in present]
        rows += [c for c in present if c not in rows]
        wide = wide.reindex(index=rows, columns=list(CONDITIONS))
        wide.index = [f"Quixote vs {agent_name(c)}" for c in wide.index]
    else:
        if not is_comparison_agent(comparison):
            raise ValueError(f"a choice table needs its comparison, one of "
                             f"{comparison_agent_expected()}; got {comparison!r}")
        wide = table.pivot(index="condition", columns="choice", values="count")
        wide = wide.reindex(index=list(CONDITIONS), columns=list(CHOICES))
        wide.index = [f"Condition {c[1:]}" for c in wide.index]
        wide.columns = [AGENT_NAMES["quixote"], agent_name(comparison), AGENT_NAMES["both"]]
    wide.columns.name = None
    return wide.astype("int64")
