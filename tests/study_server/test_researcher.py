"""The researcher's view: Table 1, participants, and exports the analysis reads."""

from __future__ import annotations

import csv
import hashlib
import hmac
import io
from collections import Counter

from sqlalchemy import select, text

from analysis.answers_schema import column_names
from analysis.loading import load_answers, load_answers_from_db
from study_server.phases.comparisons.storage import comparisons


def run_study(app, kit, people: int = 5, leave_after: int = 1):
    """``people`` full participants, one who leaves after ``leave_after`` answers."""
    for n in range(people):
        person = kit.Participant(app.test_client(), f"?PROLIFIC_PID=pid{n}")
        person.to_comparisons()
        kit.walk(person, ("first", "second", "both"))
    quitter = kit.Participant(app.test_client(), "?PROLIFIC_PID=quitter")
    quitter.to_comparisons()
    kit.walk(quitter, ("second",) * leave_after)
    quitter.form("/leave")
    kit.Participant(app.test_client(), "?PROLIFIC_PID=idle")  # at consent: no row yet


def researcher(app, kit):
    client = app.test_client()
    assert kit.log_in(client).status_code == 303
    return client


def test_table1_counts_answers_per_comparison_and_condition(app, kit):
    run_study(app, kit)
    client = researcher(app, kit)
    table = client.get("/researcher/table1.json").get_json()
    rows = client.get("/researcher/answers.json").get_json()
    independent = Counter((row["comparison"], row["condition"]) for row in rows)
    assert {(a, c): n for a, row in table["counts"].items() for c, n in row.items() if n} == (
        dict(independent))
    assert sum(independent.values()) == 16
    page = client.get("/researcher/").get_data(as_text=True)
    for (agent, condition), n in independent.items():
        assert f'data-agent="{agent}" data-condition="{condition}">{n}<' in page


def test_table1_is_the_reports_table1_of_the_exported_answers(app, kit, tmp_path):
    from analysis.tables import count_choices, table1

    run_study(app, kit)
    client = researcher(app, kit)
    path = tmp_path / "answers.csv"
    path.write_bytes(client.get("/researcher/answers.csv").data)
    report = {(r.comparison, r.condition): r.responses
              for r in table1(count_choices(load_answers(path))).itertuples()}
    live = client.get("/researcher/table1.json").get_json()["counts"]
    assert {(a, c): n for a, row in live.items() for c, n in row.items()} == {
        cell: n for cell, n in report.items() if n or cell[0] in live}
    assert sum(report.values()) == 16


def test_participants_and_their_states(app, kit):
    run_study(app, kit, people=2)
    people = researcher(app, kit).get("/researcher/participants.json").get_json()["participants"]
    assert Counter(p["state"] for p in people) == {"completed": 2, "ended_early": 1}
    assert sorted(p["answered"] for p in people) == [1, 3, 3]
    assert not any(p["abandoned"] for p in people)


def test_exports_have_the_schema_columns_and_pseudonymised_ids(app, kit, tmp_path):
    run_study(app, kit, people=2)
    client = researcher(app, kit)
    csv_text = client.get("/researcher/answers.csv").get_data(as_text=True)
    reader = csv.DictReader(io.StringIO(csv_text))
    assert tuple(reader.fieldnames) == column_names()
    records = list(reader)
    assert len(records) == 7
    expected = {hmac.new(kit.SECRET.encode(), f"prolific:{p}".encode(),
                         hashlib.sha256).hexdigest() for p in ("pid0", "pid1", "quitter")}
    assert {r["participant"] for r in records} == expected
    assert "pid0" not in csv_text and "quitter" not in csv_text
    assert {r["preview"] for r in records} == {"false"}
    (tmp_path / "answers.csv").write_text(csv_text)
    (tmp_path / "answers.json").write_bytes(client.get("/researcher/answers.json").data)
    from_csv = load_answers(tmp_path / "answers.csv")  # the analysis's own validation
    from_json = load_answers(tmp_path / "answers.json")
    assert list(from_csv["answer_id"]) == list(from_json["answer_id"])
    assert set(from_csv["comparison_index"]) == {1, 2, 3}


def test_the_database_view_is_what_the_analysis_reads(app, kit):
    run_study(app, kit, people=3)
    engine = app.extensions["quixote"].engine
    with engine.connect() as connection:
        view = connection.execute(text("SELECT * FROM answers_export"))
        assert tuple(view.keys()) == column_names()
        rows = view.fetchall()
    from_db = load_answers_from_db(str(engine.url))
    assert len(rows) == len(from_db) == 10
    exported = researcher(app, kit).get("/researcher/answers.json").get_json()
    assert sorted(from_db["answer_id"]) == sorted(r["answer_id"] for r in exported)
    shown = {(row.session_id, row.position): row for row in kit.rows(app, select(comparisons))}
    for record in exported:  # each answer is mapped to the comparison the participant saw
        row = shown[(record["session_id"], record["comparison_index"])]
        assert (record["comparison"], record["condition"], record["quixote_position"]) == (
            row.other_agent, row.condition, row.quixote_position)
        assert (record["first_replay_sha256"], record["second_replay_sha256"]) == (
            row.first_sha256, row.second_sha256)
