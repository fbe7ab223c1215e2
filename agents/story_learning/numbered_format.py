"""The numbered story format, both ways: each sentence a line ``<id> <sentence>``, each story
ended by a line ``###``. It is the format of the public crowd corpora and of the study
server's ``stories.txt`` export; :mod:`.reading` reads it, :func:`numbered_line` writes one
sentence of it and refuses a sentence that would not read back as itself.
"""

from __future__ import annotations

import re

__all__ = ["NUMBERED_LINE", "STORY_SEPARATOR", "numbered_line"]

STORY_SEPARATOR = "###"
"""The line that ends a story (white space around it is ignored)."""
NUMBERED_LINE = re.compile(r"^\s*(\d+)\s+(\S.*?)\s*$")
"""A sentence's line: its id (digits), white space, its text (white space at the ends
dropped)."""


def numbered_line(sentence_id: int | str, text: str) -> str:
    """The line ``<id> <text>``; ``ValueError`` when a reader would not get this id and this
    text back from it: the text is the story separator, is empty, holds a line break or has
    white space at its ends, or the id is not digits."""
    line = f"{sentence_id} {text}"
    if text.strip() == STORY_SEPARATOR:
        raise ValueError(f"sentence {sentence_id} is {STORY_SEPARATOR!r}, the numbered "
                         "format's story separator; expected a sentence")
    match = NUMBERED_LINE.fullmatch(line)
    if (match is None or len(line.splitlines()) != 1
            or match.groups() != (str(sentence_id), text)):
        raise ValueError(f"sentence {sentence_id} ({text[:60]!r}) would not read back as "
                         "written; expected digits for the id and one line of text without "
                         "white space at its ends")
    return line
