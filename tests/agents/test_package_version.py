"""The version a policy, a replay and ``quixote --version`` record is the installed
package's, which is ``pyproject.toml``'s."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from agents.package_version import package_version
from quixote.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_the_version_is_the_one_pyproject_gives():
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["project"]["version"]
    assert package_version() == declared


def test_quixote_version_prints_it(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"quixote-study {package_version()}"
