"""Every bad answers file ends ``quixote analyze`` with one line naming the file, the line
(and column or field) and what was expected; warnings are one readable line each."""

from __future__ import annotations

import json

import pytest

from analysis import loading
from analysis.answers_schema import column_names
from quixote.cli import main


def refused(path, capsys) -> str:
    """The one line ``quixote analyze`` prints for ``path``; it must exit 2 with no traceback."""
    assert main(["analyze", "--responses", str(path)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err and captured.out == ""
    assert lines[0].startswith(f"quixote analyze: error: {path}")
    return lines[0]


def test_an_empty_csv_names_the_file_and_what_was_expected(tmp_path, capsys):
    path = tmp_path / "answers.csv"
    path.write_text("")
    line = refused(path, capsys)
    assert "the file is empty; expected a header line naming the columns" in line
    assert "No columns to parse" not in line


def test_a_latin1_csv_names_line_and_column(tmp_path, capsys, export_csv):
    lines = export_csv.read_text(encoding="utf-8").splitlines()
    lines[3] = lines[3].replace("side_by_side", "côté")
    path = tmp_path / "latin1.csv"
    path.write_bytes(("\n".join(lines) + "\n").encode("latin-1"))
    column = lines[3].index("ô") + 1
    line = refused(path, capsys)
    assert f"{path}, line 4, column {column}: byte 0xF4 is not UTF-8; expected a UTF-8" in line


def test_a_truncated_json_names_the_file_line_and_column(tmp_path, capsys, rows):
    text = json.dumps(rows[:3], indent=1)
    path = tmp_path / "answers.json"
    path.write_text(text[: len(text) // 2])
    line = refused(path, capsys)
    assert f"{path}, line " in line and ", column " in line
    assert "(truncated or malformed JSON); expected a JSON list of answer objects" in line


def test_a_header_only_export_is_an_error_not_an_empty_report(tmp_path, capsys):
    path = tmp_path / "answers.csv"
    path.write_text(",".join(column_names()) + "\n")
    line = refused(path, capsys)
    assert "no answers to analyse (0 rows, 0 of them from preview sessions)" in line


@pytest.mark.parametrize("document", [[], {"answers": []}])
def test_an_empty_json_export_says_it_holds_no_answers(tmp_path, capsys, document):
    path = tmp_path / "answers.json"
    path.write_text(json.dumps(document))
    line = refused(path, capsys)
    assert "no answers to analyse (0 rows, 0 of them from preview sessions)" in line
    assert "missing column" not in line


def test_a_csv_header_naming_a_column_twice_is_refused(tmp_path, capsys, export_csv):
    lines = export_csv.read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    second = header.index("playback_speed")
    header[second] = "choice"  # the export's header with 'choice' again in a later field
    path = tmp_path / "twice.csv"
    path.write_text("\n".join([",".join(header), *lines[1:]]) + "\n")
    line = refused(path, capsys)
    assert line.endswith(f"{path}, line 1 (the header): column 'choice' appears twice (fields "
                         f"{header.index('choice') + 1} and {second + 1}); expected each column "
                         "once")


def test_a_json_answer_naming_a_key_twice_is_refused(tmp_path, capsys, rows):
    text = json.dumps(rows[:2])
    path = tmp_path / "twice.json"
    path.write_text(text.replace('"choice": "quixote"', '"choice": "quixote", "choice": "other"',
                                 1))
    line = refused(path, capsys)
    assert line.endswith(f"{path}: key 'choice' appears twice in one object; expected each "
                         "column once per answer")


def test_an_all_preview_export_is_an_error(tmp_path, capsys, rows, write_export):
    path = tmp_path / "answers.csv"
    write_export(path, rows[-2:])
    line = refused(path, capsys)
    assert "no answers to analyse (2 rows, 2 of them from preview sessions)" in line


def test_a_csv_cut_off_after_the_choice_field_is_refused(tmp_path, capsys, export_csv):
    text = export_csv.read_text(encoding="utf-8")
    header = column_names()
    last = text.rstrip("\n").splitlines()[-1]
    fields = last.split(",")
    cut = ",".join(fields[: header.index("choice") + 1])
    path = tmp_path / "cut.csv"
    path.write_text(text.rstrip("\n")[: -len(last)] + cut + "\n")
    line = refused(path, capsys)
    number = len(text.rstrip("\n").splitlines())
    assert (f"{path}, line {number}: {header.index('choice') + 1} fields, expected "
            f"{len(header)} (one per column); the line stops after field 'choice'") in line


def test_a_bad_value_names_file_line_and_field(tmp_path, capsys, rows, write_export):
    rows[4]["playback_speed"] = "fast"
    path = tmp_path / "answers.csv"
    write_export(path, rows)
    line = refused(path, capsys)
    assert f"{path}, line 6: row 5: playback_speed 'fast' is not a valid float" in line


def test_warnings_are_one_readable_line_each(tmp_path, capsys, rows, write_export):
    kept = [r for r in rows if r["comparison"] == "human" and r["condition"] == "C2"][:4]
    kept += [r for r in rows if r["comparison"] == "baseline"][:40]
    path = tmp_path / "few.csv"
    write_export(path, kept)
    assert main(["analyze", "--responses", str(path), "--settings", str(small_settings(
        tmp_path))]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    warnings = [line for line in err if line.startswith("quixote analyze: warning: ")]
    assert warnings and all("UserWarning" not in line and ".py:" not in line for line in err)
    assert any("expected count 1.33 per category" in line for line in warnings)
    notes = [line for line in err if line.startswith("quixote analyze: note: ")]
    # baseline C3 (the first 40 baseline answers are C1 and C2), human C1 and C3 have no
    # answers and leave the family
    assert len(notes) == 3 and all("leaves the family of tests (3 remain" in n for n in notes)
    assert any("Quixote vs human, C1 has no answers" in n for n in notes)


def small_settings(tmp_path):
    path = tmp_path / "quick.toml"
    path.write_text("[ranking]\nbootstrap = 20\n[participants]\npermutations = 200\n")
    return path


def test_loading_a_good_file_still_works(export_csv):
    answers = loading.load_answers(export_csv)
    assert len(answers) == 201


@pytest.mark.parametrize(("text", "message"), [
    ("[tests]\nequivalence_margin = 'wide'\n", "settings.toml: line 2: tests.equivalence_margin: "
     "'wide' is not valid; expected a real number above 0.0 and below 0.5"),
    ("[ranking]\nbootstraps = 10\n", "settings.toml: line 2: ranking.bootstraps: unknown setting"),
    ("# seeds\n[ranking]\nseed = 1.0\n", "line 3: ranking.seed: 1.0 is not valid; expected a "
     "whole number at least 0"),
    ("[power]\nalpha = nan\n", "line 2: power.alpha: nan is not valid; expected a real number"),
    ("[power]\nsimulations = true\n", "line 2: power.simulations: True is not valid"),
    ("[extras]\nx = 1\n", "line 1: extras: unknown section; expected one of participants."),
    ("power = 3\n", "line 1: [power]: 3 is not a [section]"),
    ("[ranking\n", "expected a TOML settings file"),
])
def test_bad_settings_files_are_refused(tmp_path, capsys, text, message):
    path = tmp_path / "settings.toml"
    path.write_text(text)
    assert main(["analyze", "--paper", "--settings", str(path)]) == 2
    assert message in capsys.readouterr().err
