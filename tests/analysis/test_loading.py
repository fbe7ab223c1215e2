"""Loading answers from the export files and the database, and refusing bad ones."""

from __future__ import annotations

import json

import pandas as pd
import pytest
import sqlalchemy as sa

from analysis import loading, tables
from analysis.answers_schema import ANSWER_COLUMNS, column_names
from analysis.paper import paper_counts
from study_server.phases.comparisons import storage as export

SQL_TYPES = {"str": sa.Text, "int": sa.Integer, "float": sa.Float, "bool": sa.Boolean,
             "datetime": sa.Text}


def expected_counts(cells) -> dict[tuple[str, str, str], int]:
    return {(comparison, condition, choice): n
            for (comparison, condition), cell in cells.items()
            for choice, n in zip(("quixote", "other", "both"), cell, strict=True)}


def counts_of(answers: pd.DataFrame) -> dict[tuple[str, str, str], int]:
    counts = tables.count_choices(answers)
    return {(r.comparison, r.condition, r.choice): r.count for r in counts.itertuples()}


def test_csv_round_trip_reaches_the_papers_tables(export_csv, paper_cells):
    answers = loading.load_answers(export_csv)
    assert list(answers.columns) == list(column_names())
    assert len(answers) == 201 and int(answers["preview"].sum()) == 2
    assert counts_of(answers) == expected_counts(paper_cells)
    counts = tables.count_choices(answers)
    pd.testing.assert_frame_equal(counts, paper_counts())
    printed = tables.as_printed(tables.table1(counts))
    assert printed.loc["Quixote vs Baseline"].tolist() == [32, 42, 34]
    assert printed.loc["Quixote vs Human"].tolist() == [33, 25, 33]


def test_columns_are_typed(export_csv):
    answers = loading.load_answers(export_csv)
    assert str(answers["quixote_position"].dtype) == "Int64"
    assert str(answers["preview"].dtype) == "boolean"
    assert answers["first_watch_seconds"].dtype == float
    assert answers["answered_at"].iloc[0] == pd.Timestamp("2024-05-01T12:00:00Z")
    assert answers["captions"].iloc[0] and not answers["rewatch"].iloc[0]


def test_json_export_list_and_object_forms_load_alike(tmp_path, rows, export_csv):
    from_csv = loading.load_answers(export_csv)
    native = [dict(r, preview=r["preview"] == "true", captions=True, rewatch=False)
              for r in rows]
    as_list, as_object = tmp_path / "a.json", tmp_path / "b.json"
    as_list.write_text(json.dumps(native))
    as_object.write_text(json.dumps({"answers": native}))
    for path in (as_list, as_object):
        pd.testing.assert_frame_equal(loading.load_answers(path), from_csv)


def test_only_required_columns_are_needed(tmp_path):
    path = tmp_path / "minimal.csv"
    path.write_text("answer_id,participant,condition,comparison,choice\n"
                    "a1,p1,C2,human,both\n")
    answers = loading.load_answers(path)
    assert answers["preview"].tolist() == [False]
    assert answers["quixote_position"].isna().all()
    assert counts_of(answers)[("human", "C2", "both")] == 1


def create_export(url: str, rows, as_view: bool) -> None:
    engine = sa.create_engine(url)
    metadata = sa.MetaData()
    name = "stored_answers" if as_view else loading.EXPORT_VIEW
    table = sa.Table(name, metadata, *(sa.Column(c.name, SQL_TYPES[c.dtype])
                                       for c in ANSWER_COLUMNS))
    metadata.create_all(engine)
    booleans = {c.name for c in ANSWER_COLUMNS if c.dtype == "bool"}
    with engine.begin() as connection:
        connection.execute(table.insert(), [
            {k: (v == "true") if k in booleans else v for k, v in r.items()} for r in rows])
        if as_view:
            connection.execute(sa.text(f"CREATE VIEW {loading.EXPORT_VIEW} AS "
                                       f"SELECT * FROM {name}"))
    engine.dispose()


@pytest.mark.parametrize("as_view", [False, True], ids=["table", "view"])
def test_database_round_trip_matches_the_csv(tmp_path, rows, export_csv, as_view):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    create_export(url, rows, as_view)
    from_db = loading.load_answers_from_db(url)
    pd.testing.assert_frame_equal(from_db, loading.load_answers(export_csv))


def test_database_without_the_export_view_is_refused(tmp_path):
    url = f"sqlite:///{tmp_path / 'other.db'}"
    engine = sa.create_engine(url)
    with engine.begin() as connection:
        connection.execute(sa.text("CREATE TABLE answers (answer_id TEXT)"))
    engine.dispose()
    with pytest.raises(ValueError, match="has no table or view 'answers_export'"):
        loading.load_answers_from_db(url)


def test_a_missing_database_is_refused_and_not_made(tmp_path):
    url = f"sqlite:///{tmp_path / 'missing.db'}"
    with pytest.raises(ValueError, match=r"missing.db does not exist \(no file "):
        loading.load_answers_from_db(url)
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def refusal(tmp_path, write_export):
    """Write rows to a CSV and return the message loading it is refused with."""
    def refuse(rows) -> str:
        path = tmp_path / "bad.csv"
        write_export(path, rows)
        with pytest.raises(ValueError) as error:
            loading.load_answers(path)
        return str(error.value)
    return refuse


@pytest.mark.parametrize(("column", "value", "message"), [
    ("condition", "C4", "row 3 (answer_id 'a3'): unknown condition 'C4'; expected one of C1, C2, C3"),
    ("comparison", "random", "row 3 (answer_id 'a3'): unknown comparison agent 'random'; "
                             "expected one of baseline, human"),
    ("choice", "neither", "row 3 (answer_id 'a3'): unknown choice 'neither'"),
    ("answer", "left", "row 3 (answer_id 'a3'): unknown button 'left'"),
    ("quixote_position", "3", "row 3 (answer_id 'a3'): unknown Quixote position 3"),
    ("quixote_position", "one", "row 3: quixote_position 'one' is not a valid int"),
    ("preview", "maybe", "row 3: preview 'maybe' is not a valid bool"),
    ("answered_at", "yesterday", "row 3: answered_at 'yesterday' is not a valid datetime"),
    ("participant", "", "row 3: empty 'participant'; it is required"),
])
def test_bad_values_are_refused_with_row_and_value(refusal, rows, column, value, message):
    rows[2][column] = value
    assert message in refusal(rows)


def test_missing_column_is_refused(tmp_path, rows):
    for row in rows:
        del row["choice"]
    path = tmp_path / "bad.csv"
    with open(path, "w") as handle:
        handle.write(",".join(k for k in rows[0]) + "\n")
        handle.writelines(",".join(str(v) for v in r.values()) + "\n" for r in rows)
    with pytest.raises(ValueError, match="missing column 'choice'; the answers need the columns"):
        loading.load_answers(path)


def test_duplicate_answer_id_is_refused(refusal, rows):
    rows[5]["answer_id"] = rows[1]["answer_id"]
    assert ("row 6: duplicate answer_id 'a2' (first seen in row 2)"
            in refusal(rows))


def test_participant_answering_a_condition_twice_is_refused(refusal, rows):
    rows[4]["participant"] = rows[0]["participant"]
    assert ("row 5 (answer_id 'a5'): participant 'p1' answered condition 'C1' twice "
            "(first in row 1)" in refusal(rows))


def test_button_contradicting_the_choice_is_refused(refusal, rows):
    row = rows[0]  # Quixote shown second, chosen: the button was 'second'
    assert (row["quixote_position"], row["choice"], row["answer"]) == (2, "quixote", "second")
    row["answer"] = "first"
    assert ("row 1 (answer_id 'a1'): choice 'quixote' contradicts answer 'first' with "
            "Quixote at position 2; expected choice 'other'" in refusal(rows))


def test_unknown_file_type_and_bad_json_are_refused(tmp_path):
    with pytest.raises(ValueError, match=r"unknown answers file type '\.xlsx'"):
        loading.load_answers(tmp_path / "answers.xlsx")
    path = tmp_path / "answers.json"
    path.write_text('{"rows": 3}')
    with pytest.raises(ValueError, match="expected a JSON list of answer objects"):
        loading.load_answers(path)


def test_validate_refuses_what_is_not_a_frame():
    with pytest.raises(TypeError, match="expected a pandas DataFrame of answers, got list"):
        loading.validate_answers([{"answer_id": "a1"}])


def test_preview_answers_do_not_count(export_csv):
    answers = loading.load_answers(export_csv)
    assert len(loading.without_preview(answers)) == 199
    assert counts_of(answers)[("human", "C1", "other")] == 9


def test_the_study_servers_csv_writer_round_trips(tmp_path, rows, export_csv):
    booleans = {c.name for c in ANSWER_COLUMNS if c.dtype == "bool"}
    native = [{k: (v == "true") if k in booleans else v for k, v in r.items()} for r in rows]
    path = tmp_path / "server.csv"
    path.write_text(export.answers_csv(native))
    pd.testing.assert_frame_equal(loading.load_answers(path), loading.load_answers(export_csv))
