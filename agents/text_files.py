"""Reading the text files a researcher edits (maps, corpora, mappings, plot graphs)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["byte_position", "read_text"]


def byte_position(data: bytes, offset: int) -> tuple[int, int]:
    """The 1-based line and column of byte ``offset`` of ``data`` (for errors that name the
    place of a byte, e.g. the first one that is not UTF-8)."""
    line_start = data.rfind(b"\n", 0, offset) + 1
    return data.count(b"\n", 0, offset) + 1, offset - line_start + 1


def read_text(path: str | Path) -> str:
    """The file's text as UTF-8; a file that is not UTF-8 is a ``ValueError`` naming the line.

    A folder given for a file, or a missing file, stays the ``OSError`` that names it.
    """
    path = Path(path)
    data = path.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        line, column = byte_position(data, error.start)
        raise ValueError(f"{path}: line {line}, column {column}: not UTF-8 text (byte "
                         f"0x{data[error.start]:02x}); save the file as UTF-8") from None
