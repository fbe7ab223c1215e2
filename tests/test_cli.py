"""The ``quixote`` command as a researcher runs it."""

from __future__ import annotations

import subprocess
import sys

from quixote.cli import build_parser, main


def run(*args):
    return subprocess.run([sys.executable, "-m", "quixote", *args], capture_output=True,
                          text=True, timeout=120)


def test_help_lists_the_subcommands():
    result = run("--help")
    assert result.returncode == 0
    for name in build_parser()._subparsers._group_actions[0].choices:
        assert name in result.stdout


def test_world_prints_map_legend_and_actions(tmp_path):
    png = tmp_path / "map.png"
    result = run("world", "--png", str(png))
    assert result.returncode == 0, result.stderr
    assert "C....B.." in result.stdout and "Doctor's office  door at (7, 7)" in result.stdout
    assert "Go outside Bank, Request money, Withdraw money, Pick up money" in result.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_map_is_a_clean_error(tmp_path, capsys):
    bad = tmp_path / "bad.map"
    bad.write_text("HCBDPx\n")
    assert main(["world", "--map", str(bad)]) == 2
    assert "line 1, column 6: unknown character 'x'" in capsys.readouterr().err
