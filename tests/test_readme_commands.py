"""Every ``quixote`` command in the code blocks of the README and of the documentation's pages
(``docs/*.md``) is one the command line accepts: its subcommand, its options and their values
(parsed only, not run)."""

from __future__ import annotations

import contextlib
import io
import re
import shlex
from pathlib import Path

import pytest

from quixote.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))


def commands_of(page: Path) -> list[str]:
    """The ``quixote ...`` commands of a page's fenced and indented code blocks, a command
    continued over lines with ``\\`` joined, several on a line (``;``) apart, comments and
    pipes cut off."""
    text = page.read_text(encoding="utf-8").replace("\\\n", " ")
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


def readme_commands() -> list[tuple[str, str]]:
    """(page, command) for the README and every docs page."""
    return [(str(page.relative_to(ROOT)), command)
            for page in (README, *DOCS) for command in commands_of(page)]


def test_the_readme_has_commands_to_check():
    assert len(readme_commands()) >= 20


@pytest.mark.parametrize(("page", "command"), readme_commands(),
                         ids=[f"{page}: {command}" for page, command in readme_commands()])
def test_a_readme_command_parses(page, command):
    errors = io.StringIO()
    try:
        with contextlib.redirect_stderr(errors):
            build_parser().parse_args(shlex.split(command)[1:])
    except SystemExit:
        pytest.fail(f"{page}: {command!r}: {errors.getvalue().strip()}")
