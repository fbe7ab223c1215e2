"""Every ``quixote`` command in the README's code blocks is one the command line accepts:
its subcommand, its options and their values (parsed only, not run)."""

from __future__ import annotations

import contextlib
import io
import re
import shlex
from pathlib import Path

import pytest

from quixote.cli import build_parser

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_commands() -> list[str]:
    """The ``quixote ...`` commands of the fenced and the indented code blocks, a command
    continued over lines with ``\\`` joined, several on a line (``;``) apart, comments and
    pipes cut off."""
    text = README.read_text(encoding="utf-8").replace("\\\n", " ")
    lines = [line for block in re.findall(r"```[a-z]*\n(.*?)```", text, re.S)
             for line in block.splitlines()]
    lines += [line for line in text.splitlines() if line.startswith("    quixote ")]
    commands = []
    for line in lines:
        for part in line.split(";"):
            part = re.split(r"\s+#\s|\|", part)[0].strip()
            if part.startswith("quixote "):
                commands.append(part)
    return commands


def test_the_readme_has_commands_to_check():
    assert len(readme_commands()) >= 20


@pytest.mark.parametrize("command", readme_commands())
def test_a_readme_command_parses(command):
    errors = io.StringIO()
    try:
        with contextlib.redirect_stderr(errors):
            build_parser().parse_args(shlex.split(command)[1:])
    except SystemExit:
        pytest.fail(f"{command!r}: {errors.getvalue().strip()}")
