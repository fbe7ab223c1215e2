"""The numbered story format, both ways: each sentence a line ``<id> <sentence>``, each story
ended by a line ``###``. It is the format of the public crowd corpora and of the study
server's ``stories.txt`` export; :mod:`.reading` reads it, :func:`numbered_line` writes one
sentence of it and refuses a sentence that would not read back as itself.

Some crowd corpora publish each sentence part-of-speech tagged, every token ``word/TAG`` with
a Penn Treebank tag ("Ana/NNP buy/VB some/DT bread/NN ./."); :func:`untagged` gives such a
sentence's words back ("Ana buy some bread."), and leaves any other text as it is.
"""

from __future__ import annotations

import re

__all__ = ["NUMBERED_LINE", "PENN_TAGS", "STORY_SEPARATOR", "numbered_line", "untagged"]

STORY_SEPARATOR = "###"
"""The line that ends a story (white space around it is ignored)."""
NUMBERED_LINE = re.compile(r"^\s*(\d+)\s+(\S.*?)\s*$")
"""A sentence's line: its id (digits), white space, its text (white space at the ends
dropped)."""
PENN_TAGS = frozenset({
    "CC", "CD", "DT", "EX", "FW", "IN", "JJ", "JJR", "JJS", "LS", "MD", "NN", "NNS", "NNP",
    "NNPS", "PDT", "POS", "PRP", "PRP$", "RB", "RBR", "RBS", "RP", "SYM", "TO", "UH", "VB",
    "VBD", "VBG", "VBN", "VBP", "VBZ", "WDT", "WP", "WP$", "WRB",
    ".", ",", ":", "``", "''", "-LRB-", "-RRB-", "#", "$",
})
"""The Penn Treebank's part-of-speech tags, punctuation's among them."""
_CLOSING = re.compile(r"^(?:[.,:;!?)\]}%]+|''|-RRB-|n't|['\u2019][a-z]+)$", re.IGNORECASE)
"""Tokens written against the word before them: closing punctuation, closing quotes and
brackets, and clitics ('s, n't)."""
_OPENING = frozenset({"``", "-LRB-"})
"""Tokens written against the word after them."""
_QUOTES = {"``": '"', "''": '"', "-LRB-": "(", "-RRB-": ")"}
"""How the treebank writes quotes and brackets, and how a sentence does."""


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


def untagged(text: str) -> str:
    """The words of a sentence written ``word/TAG word/TAG ...`` (every token with a Penn
    Treebank tag, :data:`PENN_TAGS`), closing punctuation and clitics against the word before
    them; any other ``text`` unchanged (a sentence with "and/or" in it is not tagged)."""
    tokens = text.split()
    pairs = [token.rpartition("/") for token in tokens]
    if not tokens or any(not word or tag not in PENN_TAGS for word, _, tag in pairs):
        return text
    words: list[str] = []
    glued = False  # the token before opened a quote or a bracket
    for word, _, _ in pairs:
        if words and (glued or _CLOSING.match(word)):
            words[-1] += _QUOTES.get(word, word)
        else:
            words.append(_QUOTES.get(word, word))
        glued = word in _OPENING
    return " ".join(words)
