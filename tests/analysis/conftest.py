"""An answers export in the study server's schema, built from the paper's counts.

Each of the paper's 199 answers becomes one row: participants are numbered within each
condition (so nobody answers a condition twice), Quixote's position alternates, the button
follows from position and choice, and two preview answers are added that must not count.
"""

from __future__ import annotations

import csv
import itertools

import pytest

from analysis.answers_schema import column_names

PAPER = {  # (comparison, condition): (quixote, other, both), the paper's Tables 2-3
    ("baseline", "C1"): (23, 2, 7), ("baseline", "C2"): (28, 10, 4),
    ("baseline", "C3"): (23, 8, 3), ("human", "C1"): (3, 9, 21),
    ("human", "C2"): (3, 13, 9), ("human", "C3"): (8, 20, 5),
}
BUTTON = {(1, "quixote"): "first", (1, "other"): "second", (2, "quixote"): "second",
          (2, "other"): "first"}


def export_rows() -> list[dict[str, object]]:
    """The export's rows, as the study server would write them."""
    rows = []
    serial = itertools.count(1)
    for condition in ("C1", "C2", "C3"):
        seat = itertools.count(1)
        for comparison in ("baseline", "human"):
            for choice, count in zip(("quixote", "other", "both"),
                                     PAPER[(comparison, condition)], strict=True):
                for _ in range(count):
                    number = next(serial)
                    position = 1 + number % 2
                    rows.append({
                        "answer_id": f"a{number}", "participant": f"p{next(seat)}",
                        "session_id": f"s{number}", "preview": "false",
                        "condition": condition, "comparison": comparison,
                        "quixote_position": position,
                        "answer": "both" if choice == "both" else BUTTON[(position, choice)],
                        "choice": choice, "comparison_index": 1 + number % 3,
                        "answered_at": "2024-05-01T12:00:00+00:00",
                        "first_replay_sha256": "0" * 64, "second_replay_sha256": "1" * 64,
                        "first_watch_seconds": 12.5, "second_watch_seconds": 11.0,
                        "design_sha256": "2" * 64, "consent_version": "1",
                        "assignment": "random", "stimulus_layout": "side_by_side",
                        "playback_speed": 4.0, "captions": "true", "rewatch": "false",
                    })
    for number in (1001, 1002):  # the researcher walking the study: must not count
        rows.append(dict(rows[0], answer_id=f"a{number}", participant="researcher",
                         session_id="preview", preview="true", comparison="human",
                         choice="other", quixote_position=1, answer="second"))
    return rows


def write_csv(path, rows) -> None:
    """Write rows with the schema's header, missing cells empty."""
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=column_names(), restval="")
        writer.writeheader()
        writer.writerows(rows)


@pytest.fixture
def rows():
    """A fresh copy of the export's rows."""
    return export_rows()


@pytest.fixture
def export_csv(tmp_path, rows):
    """The export written as CSV."""
    path = tmp_path / "answers.csv"
    write_csv(path, rows)
    return path


@pytest.fixture
def paper_cells():
    """The paper's counts: (comparison, condition) -> (quixote, other, both)."""
    return dict(PAPER)


@pytest.fixture
def write_export():
    """The CSV writer the export fixture uses, for tests that spoil rows first."""
    return write_csv
