"""``quixote analyze --min-watch-seconds``: answers whose replays did not play long enough
by the study server's clock are left out."""

from __future__ import annotations

import json
from collections import Counter

import pytest

from analysis.loading import load_answers, watched_at_least
from quixote.cli import main


@pytest.fixture
def timed_export(tmp_path, rows, write_export):
    """The export with server-measured seconds: 0-9 s for the first replay, 6 s for the
    second, and none at all for every 25th answer (an older server's export)."""
    for number, row in enumerate(rows):
        if number % 25 != 24:
            row["first_server_seconds"] = float(number % 10)
            row["second_server_seconds"] = 6.0
    path = tmp_path / "timed.csv"
    write_export(path, rows)
    return path, rows


def test_answers_under_the_minimum_or_unmeasured_are_dropped(timed_export):
    path, rows = timed_export
    answers = load_answers(path)
    kept = watched_at_least(answers, 4.0)
    expected = [r["answer_id"] for r in rows if "first_server_seconds" in r
                and r["first_server_seconds"] >= 4.0 and r["second_server_seconds"] >= 4.0]
    assert list(kept["answer_id"]) == expected and 0 < len(expected) < len(rows)
    assert len(watched_at_least(answers, 7.0)) == 0  # the second replay: 6 s everywhere
    with pytest.raises(ValueError, match="minimum watch time -1 is not valid"):
        watched_at_least(answers, -1)


def test_analyze_counts_only_the_answers_watched_long_enough(timed_export, capsys):
    path, rows = timed_export
    assert main(["analyze", "--responses", str(path), "--json",
                 "--min-watch-seconds", "2"]) == 0
    document = json.loads(capsys.readouterr().out)
    counted = [r for r in rows if r["preview"] == "false" and "first_server_seconds" in r
               and r["first_server_seconds"] >= 2.0]
    assert document["evaluations"] == len(counted)
    cell = Counter(r["choice"] for r in counted
                   if (r["comparison"], r["condition"]) == ("human", "C1"))
    test = next(t for t in document["tests"]
                if (t["comparison"], t["condition"]) == ("human", "C1"))
    assert test["counts"] == {choice: cell[choice] for choice in ("quixote", "other", "both")}
    left_out = len(rows) - len([r for r in rows if "first_server_seconds" in r
                                and r["first_server_seconds"] >= 2.0])
    assert f"({left_out} of {len(rows)} answers left out" in document["source"]
    assert main(["analyze", "--paper", "--min-watch-seconds", "4"]) == 2
    assert "the paper's counts carry no watch times" in capsys.readouterr().err
