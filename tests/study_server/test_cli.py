"""``quixote serve`` and ``quixote demo`` as a researcher runs them."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import urllib.parse
import urllib.request
from pathlib import Path

import pytest


def run_until_urls(args, env=None):
    """Start ``quixote ARGS``, read the two URL lines and where the token is, fetch both
    (logging in with the token read from there), stop the server."""
    process = subprocess.Popen([sys.executable, "-m", "quixote", *args],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               env={**os.environ, **(env or {})})
    try:
        lines = []
        for line in process.stdout:
            lines.append(line)
            if line.startswith("researcher token:"):
                break
        urls = {line.split(":", 1)[0]: line.split(":", 1)[1].strip() for line in lines
                if " URL:" in line}
        pages = []
        for name in ("participant URL", "researcher URL"):  # each its own browser
            browser = urllib.request.build_opener(urllib.request.HTTPCookieProcessor())
            with browser.open(urls[name], timeout=10) as response:
                pages.append(response.read().decode())
        page, login = pages
        where = re.search(r"researcher token: in (\S+)", lines[-1]).group(1)
        secret = Path(where).read_text().strip()
        form = urllib.parse.urlencode({"token": secret, "csrf_token": re.search(
            r'name="csrf_token" value="([^"]+)"', login).group(1)}).encode()
        with browser.open(urls["researcher URL"], data=form, timeout=10) as response:
            overview = response.read().decode()
        assert all(secret not in line for line in lines)  # the log never shows the token
        return lines, urls, page, overview
    finally:
        process.terminate()
        process.wait(timeout=30)
        process.stdout.close()


def test_demo_serves_the_default_study_and_prints_both_urls(tmp_path, replay_dir):
    lines, urls, page, overview = run_until_urls(
        ["demo", "--replays", str(replay_dir), "--port", "0", "--instance", str(tmp_path)],
        env={"QUIXOTE_RESEARCHER_TOKEN": ""})
    assert urls["participant URL"].startswith("http://127.0.0.1:")
    assert urls["researcher URL"].endswith("/researcher/login")
    assert lines[-1].strip() == (f"researcher token: in {tmp_path / 'researcher_token'} "
                                 "(never printed)")
    assert "I agree to take part" in page
    assert "Table 1" in overview
    assert (tmp_path / "study.sqlite3").is_file()  # the default database: the instance's


def test_serve_takes_a_design_and_a_database_url(tmp_path, replay_dir, kit):
    design = kit.write_design(tmp_path, study={"title": "A custom study"})
    database = tmp_path / "custom.sqlite3"
    _, _, page, _ = run_until_urls(
        ["serve", "--config", str(design), "--db", f"sqlite:///{database}", "--replays",
         str(replay_dir), "--port", "0", "--instance", str(tmp_path / "i")])
    assert "A custom study" in page and database.is_file()


def test_a_bad_design_is_refused_before_serving(tmp_path, replay_dir, kit):
    design = kit.write_design(tmp_path, stimulus={"layout": "grid"})
    result = subprocess.run(
        [sys.executable, "-m", "quixote", "serve", "--config", str(design), "--replays",
         str(replay_dir), "--instance", str(tmp_path / "i")],
        capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "stimulus.layout: 'grid' is not valid; expected one of" in result.stderr


def test_serve_without_replays_says_how_to_make_them(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "quixote", "serve", "--replays", str(tmp_path / "none"),
         "--instance", str(tmp_path / "i")], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "has no manifest.json; make one with `quixote replays --out DIR`" in result.stderr


def test_serve_refuses_an_sqlite_file_in_a_missing_folder(tmp_path, replay_dir, capsys,
                                                         monkeypatch):
    from quixote.cli import main

    monkeypatch.chdir(tmp_path)
    for url, folder in (("sqlite:///missing/dir/x.db", "missing/dir"),
                        (f"sqlite:///{tmp_path}/gone/x.db", f"{tmp_path}/gone")):
        assert main(["serve", "--db", url, "--replays", str(replay_dir), "--port", "0"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1, err
        assert f"its folder {folder} does not exist" in err and url in err, err
    assert list(tmp_path.iterdir()) == []  # no database, no instance folder


def test_commands_refuse_an_empty_or_missing_postgresql_database(postgres_url, tmp_path,
                                                                 capsys):
    import sqlalchemy as sa

    from quixote.cli import main

    server = postgres_url.rsplit("/", 1)[0]
    admin = sa.create_engine(postgres_url, isolation_level="AUTOCOMMIT")
    with admin.connect() as connection:
        connection.execute(sa.text("DROP DATABASE IF EXISTS quixote_empty"))
        connection.execute(sa.text("CREATE DATABASE quixote_empty"))
    for url, message in ((f"{server}/quixote_empty", "is empty (no tables); expected"),
                         (f"{server}/quixote_missing",
                          'database "quixote_missing" does not exist')):
        for args in (["humans", "--db", url, "--out", str(tmp_path / "out")],
                     ["analyze", "--db", url],
                     ["workbench", "--instance", str(tmp_path / "i"), "--db", url, "projects"]):
            assert main(args) == 2, args
            err = capsys.readouterr().err
            assert message in err and err.count("\n") == 1, err
    with admin.connect() as connection:
        names = connection.scalars(sa.text("SELECT datname FROM pg_database")).all()
        connection.execute(sa.text("DROP DATABASE quixote_empty"))
    admin.dispose()
    assert "quixote_missing" not in names and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("args", "expected"), [
    (["serve", "--port", "70000"], "argument --port: '70000': expected a whole number at "
                                   "least 0 and at most 65535"),
    (["serve", "--threads", "0"], "argument --threads: '0': expected a whole number at least 1"),
    (["demo", "--threads", "many"], "argument --threads: 'many' is not a whole number"),
    (["serve", "--sessions-per-address", "-1"], "argument --sessions-per-address: '-1': "
                                                "expected a whole number at least 0"),
    (["humans", "--plays", "p", "--resamples", "0"], "argument --resamples: '0': expected"),
    (["humans", "--plays", "p", "--seed", "-3"], "argument --seed: '-3': expected a whole "
                                                 "number at least 0"),
    (["humans", "--plays", "p", "--episodes", "0"], "argument --episodes: '0': expected"),
    (["humans", "--plays", "p", "--episodes", "2.5"], "'2.5' is not a whole number"),
    (["workbench", "show", "p", "--version", "0"], "argument --version: '0': expected"),
    (["workbench", "compare", "p", "1", "-2"], "argument new: '-2': expected"),
    (["workbench", "train", "p", "--episodes", "-5"], "argument --episodes: '-5': expected"),
    (["workbench", "rename", "p", "a", "b", "--base", "0"], "argument --base: '0': expected"),
])
def test_numeric_options_are_range_checked_in_one_line(args, expected, tmp_path, capsys,
                                                       monkeypatch):
    from quixote.cli import main

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exited:
        main(args)
    err = capsys.readouterr().err
    assert exited.value.code == 2 and err.count("\n") == 1, err
    assert expected in err, err
    assert list(tmp_path.iterdir()) == []  # nothing was made
