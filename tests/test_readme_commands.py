"""Every ``quixote`` command in the code blocks of the README and of the documentation's pages
(``docs/*.md``) is one the command line accepts: its subcommand, its options and their values
(parsed only, not run). The README stays a short front page: at most 200 lines, every
relative link in it (to a docs page, a heading of one, or a file of the project) leads
somewhere, and it links every docs page."""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import unicodedata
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
    assert DOCS, "no docs/*.md pages"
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


def test_the_readme_has_at_most_200_lines():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines; move the rest into docs/"


def slug(heading: str) -> str:
    """A heading's anchor, as MkDocs (Python-Markdown's ``toc``) makes it."""
    text = unicodedata.normalize("NFKD", heading).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def anchors_of(page: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)
    return {slug(heading) for heading in re.findall(r"^#{1,6}\s+(.+?)\s*#*$", text, re.M)}


def relative_links(page: Path) -> list[str]:
    """The targets of a page's Markdown links and pictures that are not web addresses, code
    left out."""
    text = page.read_text(encoding="utf-8")
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    text = re.sub(r"`[^`\n]*`", "", text)
    targets = re.findall(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)", text)
    return [t for t in targets if not re.match(r"[a-z][a-z0-9+.-]*:", t, re.I)]


def test_every_relative_link_of_the_readme_exists():
    links = relative_links(README)
    assert links, "the README links no docs page"
    broken = []
    for link in links:
        path, _, anchor = link.partition("#")
        target = (README.parent / path).resolve() if path else README
        if not target.exists():
            broken.append(f"{link}: no such file")
        elif anchor and target.suffix == ".md" and anchor not in anchors_of(target):
            broken.append(f"{link}: no heading with that anchor")
    assert not broken, broken


def test_the_readme_links_every_docs_page():
    linked = {(README.parent / link.partition("#")[0]).resolve()
              for link in relative_links(README)}
    assert not [page.name for page in DOCS if page.resolve() not in linked]
