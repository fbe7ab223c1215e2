"""Where each key of a TOML file is written, so that an error can name its line.

:mod:`tomllib` returns plain dictionaries without positions. :func:`key_lines` scans the text
once more and records, for every key path (``("actions", "withdraw_money", "requires")``),
the line it is written on: a table header (``[actions.withdraw_money]``), a key
(``label = ...``, dotted or quoted), a key inside an inline table, or an element of an array
of tables (``[[human]]``, numbered from 0 as tomllib numbers them). Values are skipped, not
parsed; the scanner assumes text that tomllib has already accepted.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["KeyLines", "key_lines"]

_BARE = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-")


class KeyLines:
    """Key path -> line number (1-based) of one TOML text."""

    def __init__(self, lines: dict[tuple, int]) -> None:
        self._lines = lines

    def line(self, path: Sequence[str | int]) -> int | None:
        """The line of ``path``, or of its longest prefix that is written (None: none is)."""
        path = tuple(path)
        for end in range(len(path), 0, -1):
            if path[:end] in self._lines:
                return self._lines[path[:end]]
        return None

    def __contains__(self, path: Sequence[str | int]) -> bool:
        return tuple(path) in self._lines


class _Scanner:
    def __init__(self, text: str) -> None:
        self.text = text
        self.i = 0
        self.line = 1
        self.lines: dict[tuple, int] = {}
        self.table: tuple = ()
        self.array_counts: dict[tuple, int] = {}

    # -- characters ----------------------------------------------------------------------
    def peek(self, ahead: int = 0) -> str:
        j = self.i + ahead
        return self.text[j] if j < len(self.text) else ""

    def advance(self, n: int = 1) -> None:
        for _ in range(n):
            if self.i < len(self.text):
                if self.text[self.i] == "\n":
                    self.line += 1
                self.i += 1

    def skip_blank(self, newlines: bool) -> None:
        """Spaces, tabs and comments (and newlines when ``newlines``)."""
        while self.i < len(self.text):
            char = self.peek()
            if char in " \t\r" or (newlines and char == "\n"):
                self.advance()
            elif char == "#":
                while self.i < len(self.text) and self.peek() != "\n":
                    self.advance()
            else:
                return

    # -- keys ----------------------------------------------------------------------------
    def key(self) -> tuple[str, ...]:
        """A dotted key: bare or quoted parts separated by dots."""
        parts = []
        while True:
            self.skip_blank(newlines=False)
            char = self.peek()
            if char in "\"'":
                parts.append(self.string())
            else:
                start = self.i
                while self.peek() in _BARE and self.peek():
                    self.advance()
                parts.append(self.text[start:self.i])
            self.skip_blank(newlines=False)
            if self.peek() != ".":
                return tuple(parts)
            self.advance()

    def string(self) -> str:
        """A quoted string (basic or literal, single- or multi-line); returns its text."""
        quote = self.peek()
        if self.text.startswith(quote * 3, self.i):
            self.advance(3)
            end = self.text.find(quote * 3, self.i)
            while quote == '"' and end > 0 and _escaped(self.text, end):
                end = self.text.find(quote * 3, end + 1)
            end = len(self.text) if end < 0 else end
            while self.text.startswith(quote, end + 3):  # up to two quotes end the content
                end += 1
            value = self.text[self.i:end]
            self.advance(end + 3 - self.i)
            return value
        self.advance()
        chars = []
        while self.i < len(self.text) and self.peek() != quote and self.peek() != "\n":
            if quote == '"' and self.peek() == "\\":
                chars.append(self.peek(1))
                self.advance(2)
                continue
            chars.append(self.peek())
            self.advance()
        self.advance()
        return "".join(chars)

    def record(self, table: tuple, key: tuple[str, ...], line: int) -> None:
        """The line of a (dotted) key and of each table its dots open."""
        for end in range(1, len(key) + 1):
            self.lines.setdefault(table + key[:end], line)

    # -- values --------------------------------------------------------------------------
    def value(self, path: tuple) -> None:
        """Skip one value, recording the keys of inline tables inside it."""
        self.skip_blank(newlines=False)
        char = self.peek()
        if char in "\"'":
            self.string()
        elif char == "{":
            self.advance()
            while True:
                self.skip_blank(newlines=True)
                if self.peek() in ("}", ""):
                    self.advance()
                    return
                if self.peek() == ",":
                    self.advance()
                    continue
                line = self.line
                key = self.key()
                self.record(path, key, line)
                self.skip_blank(newlines=False)
                self.advance()  # '='
                self.value(path + key)
        elif char == "[":
            self.advance()
            index = 0
            while True:
                self.skip_blank(newlines=True)
                if self.peek() in ("]", ""):
                    self.advance()
                    return
                if self.peek() == ",":
                    self.advance()
                    index += 1
                    continue
                self.lines.setdefault(path + (index,), self.line)
                self.value(path + (index,))
        else:
            while self.i < len(self.text) and self.peek() not in ",]}\n#":
                self.advance()

    def document(self) -> dict[tuple, int]:
        while True:
            self.skip_blank(newlines=True)
            if self.i >= len(self.text):
                return self.lines
            line = self.line
            if self.text.startswith("[[", self.i):
                self.advance(2)
                name = self.key()
                self.advance(2)
                index = self.array_counts.get(name, 0)
                self.array_counts[name] = index + 1
                self.table = name + (index,)
                self.lines.setdefault(name, line)
                self.lines[self.table] = line
            elif self.peek() == "[":
                self.advance()
                self.table = self.key()
                self.advance()
                self.record((), self.table, line)
                self.lines[self.table] = line
            else:
                key = self.key()
                self.record(self.table, key, line)
                self.skip_blank(newlines=False)
                self.advance()  # '='
                self.value(self.table + key)


def _escaped(text: str, end: int) -> bool:
    """Whether the quote at ``end`` is escaped by an odd run of backslashes."""
    count = 0
    while end - count - 1 >= 0 and text[end - count - 1] == "\\":
        count += 1
    return count % 2 == 1


def key_lines(text: str) -> KeyLines:
    """The line of every key path of a TOML text (one tomllib accepts)."""
    return KeyLines(_Scanner(text).document())
