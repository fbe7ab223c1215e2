"""A database a command reads that is missing, empty or not a study's: one line naming it,
exit 2, and no file made, for every command that reads one (``quixote humans``, ``quixote
analyze``, ``quixote workbench`` but ``create``), through the one check they share."""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

import pytest

from quixote.cli import main
from quixote.study_database import check_study_database

COMMANDS = {
    "humans": lambda url: ["humans", "--db", url, "--out", "exported"],
    "analyze": lambda url: ["analyze", "--db", url],
    "analyze --out": lambda url: ["analyze", "--db", url, "--out", "report"],
    "workbench projects": lambda url: ["workbench", "--instance", "instance", "--db", url,
                                       "projects"],
    "workbench show": lambda url: ["workbench", "--instance", "instance", "--db", url, "show",
                                   "p"],
    "workbench upload": lambda url: ["workbench", "--instance", "instance", "--db", url,
                                     "upload", "p", "stories.txt"],
}


def files_in(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.fixture
def here(tmp_path, monkeypatch) -> Path:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "stories.txt").write_text("Sam woke up.\nSam left.\n")
    return tmp_path


def run(args, capsys) -> tuple[int, str]:
    code = main(args)
    captured = capsys.readouterr()
    assert captured.out == ""
    return code, captured.err


@pytest.mark.parametrize("command", COMMANDS)
def test_a_missing_database_is_one_line_naming_it_and_makes_nothing(here, capsys, command):
    before = files_in(here)
    code, err = run(COMMANDS[command]("sqlite:///nonexistent.db"), capsys)
    assert code == 2
    name = command.split()[0]
    assert err == (f"quixote {name}: error: database sqlite:///nonexistent.db does not exist "
                   f"(no file nonexistent.db); {err.split('; ', 1)[1]}")
    assert err.count("\n") == 1 and "Traceback" not in err
    assert files_in(here) == before  # no database, no --out folder, no instance folder


@pytest.mark.parametrize("command", COMMANDS)
def test_an_empty_database_is_one_line_and_stays_as_it_was(here, capsys, command):
    sqlite3.connect(here / "empty.db").close()  # an empty file, as SQLite makes one
    before = files_in(here)
    code, err = run(COMMANDS[command]("sqlite:///empty.db"), capsys)
    assert code == 2
    assert "error: database sqlite:///empty.db is empty (no tables); expected " in err
    assert err.count("\n") == 1
    assert files_in(here) == before and (here / "empty.db").stat().st_size == 0


def test_the_default_instance_database_of_the_workbench(here, capsys):
    code, err = run(["workbench", "projects"], capsys)
    assert code == 2
    assert f"database sqlite:///{here / 'instance' / 'study.sqlite3'} does not exist" in err
    assert "or `quixote workbench create`" in err
    assert files_in(here) == ["stories.txt"]
    assert main(["workbench", "create", "first"]) == 0  # create makes it
    assert main(["workbench", "projects"]) == 0
    assert "first" in capsys.readouterr().out


def test_a_database_without_what_the_command_reads(here, capsys):
    with sqlite3.connect(here / "other.db") as connection:
        connection.execute("CREATE TABLE sessions (id TEXT)")
    code, err = run(["humans", "--db", "sqlite:///other.db", "--out", "x"], capsys)
    assert code == 2 and "has no table or view 'plays', 'play_steps'; expected" in err
    code, err = run(["analyze", "--db", "sqlite:///other.db"], capsys)
    assert code == 2 and "has no table or view 'answers_export'" in err
    assert files_in(here) == ["other.db", "stories.txt"]


@pytest.mark.parametrize(("url", "message"), [
    ("sqlite://", "database sqlite:// is in memory, so it holds nothing"),
    ("sqlite:///:memory:", "is in memory"),
    ("not a url", "database URL 'not a url' is not valid; expected an SQLAlchemy URL"),
    ("nosuchdialect://x/y", "database nosuchdialect://x/y cannot be opened"),
])
def test_urls_that_name_no_database(url, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        check_study_database(url, ("plays",))


def test_a_file_that_is_no_database(tmp_path):
    (tmp_path / "notes.db").write_text("not SQLite, " * 20)
    with pytest.raises(ValueError, match=r"cannot be read \(file is not a database\)"):
        check_study_database(f"sqlite:///{tmp_path / 'notes.db'}", ("plays",))


def test_a_study_database_passes_and_is_left_as_it_was(tmp_path):
    from study_server.storage.db import create_study_engine, sqlite_url
    from study_server.storage.schema import init_db

    url = sqlite_url(tmp_path / "study.sqlite3")
    engine = create_study_engine(url)
    init_db(engine)
    engine.dispose()
    before = {p.name: os.stat(p).st_mtime_ns for p in tmp_path.iterdir()}
    assert check_study_database(url, ("plays", "answers_export")) == url
    assert {p.name: os.stat(p).st_mtime_ns for p in tmp_path.iterdir()} == before


def test_a_password_is_never_shown():
    with pytest.raises(ValueError) as caught:
        check_study_database("postgresql+psycopg://user:s3cret@127.0.0.1:1/study", ("plays",))
    assert "s3cret" not in str(caught.value) and "user:***@" in str(caught.value)
