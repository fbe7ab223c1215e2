"""The paper's shipped data and Tables 1-3."""

from __future__ import annotations

import pandas as pd
import pytest

from analysis import paper, tables


def test_shipped_counts_are_the_papers_tables_2_and_3(paper_cells):
    counts = paper.paper_counts()
    assert list(counts.columns) == ["comparison", "condition", "choice", "count"]
    assert len(counts) == 18 and int(counts["count"].sum()) == 199
    for (comparison, condition), cell in paper_cells.items():
        assert tables.choice_table(counts, comparison).query(
            f"condition == '{condition}'")["count"].tolist() == list(cell)


def test_table1_as_printed_equals_the_sums_of_tables_2_and_3(paper_cells):
    reported = paper.paper_reported()
    derived = tables.table1(paper.paper_counts())
    for row in derived.itertuples():
        assert row.responses == sum(paper_cells[(row.comparison, row.condition)])
        assert row.responses == reported.table1_responses[row.comparison][row.condition]
    assert derived["responses"].sum() == reported.evaluations == 199
    assert reported.participants == 83


def test_tables_print_as_in_the_paper():
    counts = paper.paper_counts()
    t1 = tables.as_printed(tables.table1(counts))
    assert list(t1.index) == ["Quixote vs Human", "Quixote vs Baseline"]
    assert list(t1.columns) == ["C1", "C2", "C3"]
    t2 = tables.as_printed(tables.table2(counts), "baseline")
    assert list(t2.columns) == ["Quixote", "Baseline", "Both"]
    assert t2.loc["Condition 2"].tolist() == [28, 10, 4]
    t3 = tables.as_printed(tables.table3(counts), "human")
    assert list(t3.columns) == ["Quixote", "Human", "Both"]
    assert t3.loc["Condition 3"].tolist() == [8, 20, 5]


def test_counting_fills_empty_cells_with_zero():
    answers = pd.DataFrame({"comparison": ["human"], "condition": ["C3"], "choice": ["both"],
                            "preview": [False]})
    counts = tables.count_choices(answers)
    assert len(counts) == 18 and counts["count"].tolist().count(0) == 17
    assert tables.table1(counts)["responses"].tolist() == [0, 0, 0, 0, 0, 1]


def test_answers_from_counts_inverts_counting():
    counts = paper.paper_counts()
    pd.testing.assert_frame_equal(tables.count_choices(tables.answers_from_counts(counts)),
                                  counts)


@pytest.mark.parametrize(("change", "message"), [
    ({"choice": "maybe"}, "unknown choice 'maybe' in counts"),
    ({"condition": "C9"}, "unknown condition 'C9' in counts"),
    ({"count": -2}, "count -2 is not a non-negative whole number"),
    ({"count": 2.5}, "count 2.5 is not a non-negative whole number"),
])
def test_bad_counts_frames_are_refused(change, message):
    counts = paper.paper_counts().astype({"count": object})
    for column, value in change.items():
        counts.loc[3, column] = value
    with pytest.raises(ValueError) as error:
        tables.table1(counts)
    assert message in str(error.value)


def test_counts_frame_problems_are_refused():
    counts = paper.paper_counts()
    with pytest.raises(ValueError, match="counts lack column 'count'"):
        tables.table1(counts.drop(columns="count"))
    with pytest.raises(ValueError, match="counts list baseline C1 quixote twice"):
        tables.table1(pd.concat([counts, counts.head(1)]))
    with pytest.raises(ValueError, match="unknown comparison 'random'"):
        tables.choice_table(counts, "random")
    with pytest.raises(TypeError, match="expected a pandas DataFrame of counts, got dict"):
        tables.table1({"count": [1]})
