"""Reading the study's answers, from its export files or its database, and refusing bad ones.

Three sources give the same validated table (one row per answer, the columns of
:mod:`analysis.answers_schema`, typed):

- a CSV export: one header line with the column names, then one line per answer;
- a JSON export: a list of objects keyed by column name, or an object whose ``"answers"``
  member is such a list;
- the study server's database, through :func:`load_answers_from_db`.

The database contract, which the study server provides
---------------------------------------------------------
``load_answers_from_db(url)`` opens ``url`` with SQLAlchemy (any dialect SQLAlchemy
supports: ``sqlite:///study.db``, ``postgresql+psycopg://...``) and runs one query::

    SELECT <the answer columns> FROM answers_export

``answers_export`` is a table or a view holding exactly the columns of
:data:`analysis.answers_schema.ANSWER_COLUMNS`, with the same names and one row per stored
answer, preview answers included (their ``preview`` column is true; the analysis leaves them
out). Optional columns may be absent or NULL; every required column must be present. Values
may use the database's native types (integers, booleans or 0/1, timestamps) or their text
form, exactly as in the CSV export.

Validation
----------
A missing required column, an unknown condition, comparison agent (every agent a study
design may name is known: :func:`analysis.answers_schema.is_comparison_agent`), choice or
button, a value of the wrong type, a duplicate ``answer_id``, a participant answering one
condition twice, and a button that contradicts the un-blinded choice are each refused with a
``ValueError`` that names the row (counted from 1, the header not counted) and quotes the
value. Columns outside the schema are ignored. Before that, the file's form: a CSV header
or a JSON answer object that names a column twice is refused with the file and the column
(JSON would keep the last value silently); an empty JSON list reads as no answers, like a
CSV with only its header.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable, Mapping, Sequence
from datetime import date, datetime
from pathlib import Path
from typing import Any

import pandas as pd

from analysis.answers_schema import (
    ANSWER_COLUMNS,
    CHOICES,
    CONDITIONS,
    RAW_ANSWERS,
    REQUIRED_COLUMNS,
    AnswerColumn,
    column_names,
    comparison_agent_expected,
    is_comparison_agent,
)

__all__ = [
    "EXPORT_VIEW",
    "load_answers",
    "load_answers_from_db",
    "read_answers_file",
    "validate_answers",
    "watched_at_least",
    "without_preview",
]

EXPORT_VIEW = "answers_export"
"""The table or view of the study database that :func:`load_answers_from_db` reads."""

_TRUE = frozenset({"true", "1", "yes", "t", "y"})
_FALSE = frozenset({"false", "0", "no", "f", "n"})
_CHOSEN_BY_POSITION = {
    # (quixote_position, button) -> the un-blinded choice it means
    (1, "first"): "quixote", (1, "second"): "other",
    (2, "first"): "other", (2, "second"): "quixote",
}


def load_answers(path: str | Path) -> pd.DataFrame:
    """Read and validate an answers export (``.csv`` or ``.json``).

    Parameters
    ----------
    path
        The export file written by the study server.

    Returns
    -------
    pandas.DataFrame
        Every answer (preview ones included), typed; see :func:`validate_answers`.

    Examples
    --------
    >>> answers = load_answers("answers.csv")  # doctest: +SKIP
    >>> without_preview(answers).groupby("comparison").size()  # doctest: +SKIP
    """
    frame = read_answers_file(path)
    return validate_answers(frame, source=str(path), lines=frame.attrs.get("lines"))


def read_answers_file(path: str | Path) -> pd.DataFrame:
    """Read an export file into an untyped frame (every cell as written), checking only its
    form: UTF-8 text, a CSV header and rows of as many fields, or well-formed JSON.

    A CSV frame carries each row's line number in ``frame.attrs["lines"]``. Every refusal
    is a ``ValueError`` naming the file, the line (and column or field) and what was
    expected.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".json"):
        raise ValueError(f"unknown answers file type {path.suffix!r} of {str(path)!r}; "
                         "expected .csv or .json")
    text = _read_text(path)
    if not text.strip():
        raise ValueError(f"{path}: the file is empty; expected "
                         + ("a header line naming the columns (" + ", ".join(REQUIRED_COLUMNS)
                            + ", ...) and one line per answer" if suffix == ".csv"
                            else "a JSON list of answer objects"))
    if suffix == ".csv":
        return _read_csv(path, text)
    try:
        document = json.loads(text, object_pairs_hook=_without_repeated_keys)
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}, line {error.lineno}, column {error.colno}: {error.msg} "
                         "(truncated or malformed JSON); expected a JSON list of answer "
                         "objects") from None
    except _RepeatedKey as error:
        raise ValueError(f"{path}: key {error.key!r} appears twice in one object; expected "
                         "each column once per answer") from None
    if isinstance(document, Mapping) and "answers" in document:
        document = document["answers"]
    if not isinstance(document, list) or not all(isinstance(r, Mapping) for r in document):
        raise ValueError(f"{path}: expected a JSON list of answer objects (or an object "
                         f"with an 'answers' list), got {type(document).__name__}")
    # an empty list holds no answers (like a CSV with only its header), not a file without
    # columns: the analysis then says there is nothing to analyse
    return pd.DataFrame.from_records(document, columns=_columns_in(document) or column_names())


class _RepeatedKey(ValueError):
    """A JSON object that names one key twice (``json`` would keep the last silently)."""

    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _without_repeated_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object as a dict, refusing a key given twice."""
    document: dict[str, Any] = {}
    for key, value in pairs:
        if key in document:
            raise _RepeatedKey(key)
        document[key] = value
    return document


def _read_text(path: Path) -> str:
    data = path.read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        from agents.text_files import byte_position  # only on this error path: it loads agents

        line, column = byte_position(data, error.start)
        raise ValueError(f"{path}, line {line}, column {column}: byte "
                         f"0x{data[error.start]:02X} is not UTF-8; expected a UTF-8 file as "
                         "the study server writes (re-save it as UTF-8)") from None


def _read_csv(path: Path, text: str) -> pd.DataFrame:
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    rows, lines = [], []
    header: list[str] | None = None
    try:
        for fields in reader:
            if not fields:
                continue  # a blank line
            if header is None:
                header = [name.strip() for name in fields]
                _check_header(path, reader.line_num, header)
                continue
            if len(fields) != len(header):
                raise ValueError(_field_count_message(path, reader.line_num, header, fields))
            rows.append(fields)
            lines.append(reader.line_num)
    except csv.Error as error:
        raise ValueError(f"{path}, line {reader.line_num}: {error}; expected CSV as the "
                         "study server writes it") from None
    assert header is not None  # the text is not blank
    frame = pd.DataFrame(rows, columns=header, dtype=object)
    frame.attrs["lines"] = lines
    return frame


def _check_header(path: Path, line: int, header: list[str]) -> None:
    """Refuse a header that names a column twice (pandas would keep both, and one of them
    would be read as the answers' values)."""
    seen: dict[str, int] = {}
    for field, name in enumerate(header, start=1):
        if name in seen:
            raise ValueError(f"{path}, line {line} (the header): column {name!r} appears "
                             f"twice (fields {seen[name]} and {field}); expected each column "
                             "once")
        seen[name] = field


def _field_count_message(path: Path, line: int, header: list[str], fields: list[str]) -> str:
    where = f"{path}, line {line}: {len(fields)} fields, expected {len(header)} (one per column"
    if len(fields) < len(header):
        return (f"{where}); the line stops after field {header[len(fields) - 1]!r} (is the "
                f"file cut off?), missing {header[len(fields)]!r} onwards")
    return f"{where}); {len(fields) - len(header)} extra field(s) after {header[-1]!r}"


def load_answers_from_db(url: str) -> pd.DataFrame:
    """Read and validate every answer stored in the study database at ``url``.

    Queries the table or view ``answers_export`` (see the module docstring for the
    contract) through SQLAlchemy Core. A database that does not exist, is empty or has no
    ``answers_export`` is a ``ValueError`` naming it, and no file is made
    (:func:`quixote.study_database.check_study_database`).

    Examples
    --------
    >>> answers = load_answers_from_db("sqlite:///study.db")  # doctest: +SKIP
    """
    import sqlalchemy as sa

    from quixote.study_database import check_study_database

    # before anything connects: SQLite would make a missing file, empty
    check_study_database(url, (EXPORT_VIEW,), "expected a study's database with its answers "
                                              "export, made by `quixote serve`")
    engine = sa.create_engine(url)
    try:
        with engine.connect() as connection:
            inspector = sa.inspect(connection)
            present = {c["name"] for c in inspector.get_columns(EXPORT_VIEW)}
            wanted = [name for name in column_names() if name in present]
            query = sa.select(*(sa.column(n) for n in wanted)).select_from(sa.table(EXPORT_VIEW))
            rows = connection.execute(query).fetchall()
    finally:
        engine.dispose()
    frame = pd.DataFrame.from_records([tuple(r) for r in rows], columns=wanted)
    return validate_answers(frame)


def validate_answers(frame: pd.DataFrame, source: str | None = None,
                     lines: Sequence[int] | None = None) -> pd.DataFrame:
    """Check and type an untyped answers frame; refuse the first bad row with a ``ValueError``.

    ``source`` (a file name) and ``lines`` (each row's line in it) make the messages name
    the file and line: ``answers.csv, line 4: row 3 (answer_id 'a3'): ...``.

    Returns a new frame with every schema column, in export order: text columns as strings,
    ``int`` columns as nullable ``Int64``, ``bool`` as nullable ``boolean`` (``preview``
    missing counts as false), ``float`` as ``float64`` and ``datetime`` as UTC timestamps.

    Examples
    --------
    >>> raw = pd.DataFrame({"answer_id": ["a1"], "participant": ["p1"], "condition": ["C1"],
    ...                     "comparison": ["baseline"], "choice": ["quixote"]})
    >>> row = validate_answers(raw).iloc[0]
    >>> row["condition"], row["choice"], bool(row["preview"]), row["quixote_position"]
    ('C1', 'quixote', False, <NA>)
    """
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"expected a pandas DataFrame of answers, got {type(frame).__name__}")
    missing = [name for name in REQUIRED_COLUMNS if name not in frame.columns]
    if missing:
        where = f"{source}, line 1 (the header): " if lines is not None else (
            f"{source}: " if source else "")
        raise ValueError(f"{where}missing column {missing[0]!r}; the answers need the columns "
                         f"{', '.join(REQUIRED_COLUMNS)} (see analysis.answers_schema)")
    records = frame.to_dict(orient="records")
    try:
        typed = {column.name: [_parse_cell(column, record.get(column.name), row)
                               for row, record in enumerate(records, start=1)]
                 for column in ANSWER_COLUMNS}
        answers = pd.DataFrame({column.name: pd.Series(typed[column.name], dtype=_PANDAS_DTYPES[
            column.dtype], index=range(len(records))) for column in ANSWER_COLUMNS})
        answers["preview"] = answers["preview"].fillna(False)
        _check_domains(answers)
        _check_consistency(answers)
        _check_duplicates(answers)
    except _RowError as error:
        raise ValueError(_located(error, source, lines)) from None
    return answers


class _RowError(ValueError):
    """A refusal of one row (counted from 1), located by :func:`validate_answers`."""

    def __init__(self, row: int, message: str) -> None:
        super().__init__(message)
        self.row = row


def _located(error: _RowError, source: str | None, lines: Sequence[int] | None) -> str:
    if source is None:
        return str(error)
    if lines is not None and 0 < error.row <= len(lines):
        return f"{source}, line {lines[error.row - 1]}: {error}"
    return f"{source}: {error}"


def without_preview(answers: pd.DataFrame) -> pd.DataFrame:
    """The answers that count: those not given in the researcher's preview sessions."""
    if "preview" not in answers.columns:
        return answers
    return answers[~answers["preview"].fillna(False).astype(bool)]


def watched_at_least(answers: pd.DataFrame, seconds: float) -> pd.DataFrame:
    """The answers whose two replays each played at least ``seconds`` by the server's clock
    (``first_server_seconds`` and ``second_server_seconds``); an answer without those
    measurements (an older export) is dropped too, since it cannot be shown to qualify.

    Examples
    --------
    >>> raw = pd.DataFrame({"answer_id": ["a1", "a2"], "participant": ["p1", "p2"],
    ...                     "condition": ["C1", "C1"], "comparison": ["human", "human"],
    ...                     "choice": ["both", "both"], "first_server_seconds": [9.0, 2.0],
    ...                     "second_server_seconds": [8.5, 9.0]})
    >>> list(watched_at_least(validate_answers(raw), 5.0)["answer_id"])
    ['a1']
    """
    if isinstance(seconds, bool) or not isinstance(seconds, int | float) \
            or not math.isfinite(seconds) or seconds < 0:
        raise ValueError(f"minimum watch time {seconds!r} is not valid; expected seconds >= 0")
    first, second = answers["first_server_seconds"], answers["second_server_seconds"]
    return answers[(first >= seconds) & (second >= seconds)]


# --- parsing one cell ------------------------------------------------------------------------

_PANDAS_DTYPES = {"str": object, "int": "Int64", "float": "float64", "bool": "boolean",
                  "datetime": "datetime64[ns, UTC]"}


def _columns_in(records: Sequence[Mapping[str, Any]]) -> list[str]:
    """Every key of the records, in first-seen order."""
    return list(dict.fromkeys(key for record in records for key in record))


def _is_empty(value: Any) -> bool:
    if value is None or value is pd.NA or value is pd.NaT:
        return True
    if isinstance(value, float) and math.isnan(value):
        return True
    return isinstance(value, str) and value.strip() == ""


def _parse_cell(column: AnswerColumn, value: Any, row: int) -> Any:
    """One cell, converted to the column's type, or a ``ValueError`` naming row and value."""
    if _is_empty(value):
        if column.required:
            raise _RowError(row, f"row {row}: empty {column.name!r}; it is required")
        return None
    try:
        return _PARSERS[column.dtype](value)
    except (TypeError, ValueError):
        raise _RowError(row, f"row {row}: {column.name} {value!r} is not a valid "
                             f"{column.dtype} ({column.description})") from None


def _parse_str(value: Any) -> str:
    if isinstance(value, bool | float | dict | list):
        raise TypeError(value)
    return str(value).strip()


def _parse_int(value: Any) -> int:
    if isinstance(value, bool):
        raise TypeError(value)
    if isinstance(value, float):
        if not value.is_integer():
            raise ValueError(value)
        return int(value)
    return int(str(value).strip())


def _parse_float(value: Any) -> float:
    if isinstance(value, bool):
        raise TypeError(value)
    return float(str(value).strip()) if isinstance(value, str) else float(value)


def _parse_bool(value: Any) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, int) and value in (0, 1):
        return bool(value)
    text = str(value).strip().lower()
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    raise ValueError(value)


def _parse_datetime(value: Any) -> pd.Timestamp:
    if not isinstance(value, str | datetime | date):
        raise TypeError(value)
    stamp = pd.Timestamp(value)
    return stamp.tz_localize("UTC") if stamp.tzinfo is None else stamp.tz_convert("UTC")


_PARSERS: dict[str, Callable[[Any], Any]] = {
    "str": _parse_str, "int": _parse_int, "float": _parse_float, "bool": _parse_bool,
    "datetime": _parse_datetime,
}


# --- checks across cells and rows ------------------------------------------------------------

def _row_label(answers: pd.DataFrame, index: int) -> str:
    return f"row {index + 1} (answer_id {answers.at[index, 'answer_id']!r})"


def _check_domains(answers: pd.DataFrame) -> None:
    allowed: dict[str, tuple[Any, ...]] = {
        "condition": CONDITIONS, "choice": CHOICES,
        "answer": RAW_ANSWERS, "quixote_position": (1, 2), "comparison_index": (1, 2, 3),
    }
    what = {"condition": "condition", "comparison": "comparison agent", "choice": "choice",
            "answer": "button", "quixote_position": "Quixote position",
            "comparison_index": "comparison index"}
    for name, values in allowed.items():
        column = answers[name]
        bad = column.notna() & ~column.isin(values)
        if bad.any():
            index = int(bad.to_numpy().nonzero()[0][0])
            value = column.iat[index]
            value = value.item() if hasattr(value, "item") else value
            raise _RowError(index + 1, f"{_row_label(answers, index)}: unknown {what[name]} "
                             f"{value!r}; expected one of "
                             f"{', '.join(str(v) for v in values)}")
    agents = answers["comparison"]
    bad = agents.notna() & ~agents.map(is_comparison_agent).astype(bool)
    if bad.any():
        index = int(bad.to_numpy().nonzero()[0][0])
        raise _RowError(index + 1, f"{_row_label(answers, index)}: unknown comparison agent "
                         f"{agents.iat[index]!r}; expected one of "
                         f"{comparison_agent_expected()}")


def _check_consistency(answers: pd.DataFrame) -> None:
    """The button pressed, where Quixote was shown, and the un-blinded choice must agree."""
    for index, (position, button, choice) in enumerate(zip(
            answers["quixote_position"], answers["answer"], answers["choice"], strict=True)):
        if button is None or pd.isna(button):
            continue
        if button == "both":
            expected = "both"
        elif position is pd.NA or pd.isna(position):
            continue
        else:
            expected = _CHOSEN_BY_POSITION[(int(position), button)]
        if choice != expected:
            raise _RowError(index + 1, f"{_row_label(answers, index)}: choice {choice!r} contradicts "
                             f"answer {button!r} with Quixote at position "
                             f"{position}; expected choice {expected!r}")


def _check_duplicates(answers: pd.DataFrame) -> None:
    repeated = answers["answer_id"].duplicated()
    if repeated.any():
        index = int(repeated.to_numpy().nonzero()[0][0])
        first = int((answers["answer_id"] == answers.at[index, "answer_id"]).to_numpy()
                    .nonzero()[0][0])
        raise _RowError(index + 1, f"row {index + 1}: duplicate answer_id "
                         f"{answers.at[index, 'answer_id']!r} (first seen in row {first + 1})")
    counted = answers[~answers["preview"].astype(bool)]
    twice = counted.duplicated(subset=["participant", "condition"])
    if twice.any():
        index = int(counted.index[twice.to_numpy()][0])
        participant, condition = answers.at[index, "participant"], answers.at[index, "condition"]
        first = int(counted.index[((counted["participant"] == participant)
                                   & (counted["condition"] == condition)).to_numpy()][0])
        raise _RowError(index + 1, f"{_row_label(answers, index)}: participant {participant!r} answered "
                         f"condition {condition!r} twice (first in row {first + 1}); expected "
                         "one answer per participant and condition")
