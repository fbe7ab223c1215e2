"""What a written sentence is, for the story-writing phase and the story reader alike: its
text normalised one way, and the rule that tells a sentence from a line that is not one.

Normalised text (:func:`normalise_text`): a tab becomes a space; control characters, lone
surrogates (which no UTF-8 file can hold) and the zero-width characters U+200B-U+200D,
U+2060 and U+FEFF are dropped; then the text is put in NFC (so "Cafe" with a combining
acute and "Café" are one text). A sentence (:func:`normalise_sentence`) also has each run of
white space made one space and none at its ends. Both are idempotent. The writing phase
stores what it normalised; the reader (:mod:`.reading`) normalises every sentence it reads.

A sentence (:func:`sentence_problem`) is written in words: at least :data:`MIN_WORDS` of
them, a word being a run of letters (Unicode categories ``L*``) with the combining marks on
them and an apostrophe or hyphen inside ("didn't", "X-ray"). Digits and punctuation may be
there but make no word. Not letters: the Hangul fillers (U+115F, U+1160, U+3164, U+FFA0) and
every other default-ignorable code point, which are drawn as nothing. So a line of ".", of
"a", of fillers, of combining marks or of invisible characters is not a sentence, and
neither is the numbered format's story separator ``###``.

Where a sentence ends (:func:`split_at_sentence_ends`): after ``.``, ``!`` or ``?`` (closing
quotes and brackets with it) followed by a space and a capital or a digit, unless the text
before it ends with one of the given abbreviations ("Dr."), and at every line break. The
writing phase checks one sentence a line with it (the design's abbreviations), and the story
reader splits free text with it when spaCy is not installed. With spaCy the reader uses its
sentencizer, which knows more abbreviations; the writing phase never does, because the study
server runs without the parser. The two never meet: the writing phase's exports give the
reader one sentence a line (numbered) or a list of sentences (JSONL), which it takes as they
are, never splitting them.
"""

from __future__ import annotations

import re
import unicodedata

from agents.story_learning.numbered_format import STORY_SEPARATOR

__all__ = [
    "MIN_WORDS",
    "ZERO_WIDTH",
    "is_letter",
    "normalise_sentence",
    "normalise_text",
    "quoted",
    "sentence_problem",
    "split_at_sentence_ends",
    "words",
]

MIN_WORDS = 2
"""Fewest words of a sentence. The learner reads an event off a sentence's verb, its subject
and what it acts on (:class:`agents.story_learning.parsing.SentenceFeatures`); one word ("a",
"Left.") names no one doing anything, while two already can ("Sam left.", "I paid.")."""
ZERO_WIDTH = frozenset("\u200b\u200c\u200d\u2060\ufeff")
"""Dropped from every text: zero-width space, non-joiner and joiner, word joiner, and the
zero-width no-break space (a byte-order mark inside a text)."""
_DEFAULT_IGNORABLE = (
    (0x00AD, 0x00AD), (0x034F, 0x034F), (0x061C, 0x061C), (0x115F, 0x1160),
    (0x17B4, 0x17B5), (0x180B, 0x180F), (0x200B, 0x200F), (0x202A, 0x202E),
    (0x2060, 0x206F), (0x3164, 0x3164), (0xFE00, 0xFE0F), (0xFEFF, 0xFEFF),
    (0xFFA0, 0xFFA0), (0xFFF0, 0xFFF8), (0x1BCA0, 0x1BCA3), (0x1D173, 0x1D17A),
    (0xE0000, 0xE0FFF),
)
"""Unicode's Default_Ignorable_Code_Point ranges (DerivedCoreProperties.txt, 15.1), which
``unicodedata`` does not expose: characters drawn as nothing, the Hangul fillers among them."""
_INNER = frozenset("'-\u2019\u2010\u2011")
"""Characters that keep a word whole between two letters: apostrophes and hyphens."""
_DROPPED_CATEGORIES = frozenset({"Cc", "Cs"})


def _ignorable(char: str) -> bool:
    point = ord(char)
    return any(low <= point <= high for low, high in _DEFAULT_IGNORABLE)


def is_letter(char: str) -> bool:
    """Whether ``char`` is a letter that shows: category ``L*`` and not default-ignorable
    (the Hangul filler U+3164 is category ``Lo`` but no letter here)."""
    return unicodedata.category(char).startswith("L") and not _ignorable(char)


def normalise_text(text: str) -> str:
    """``text`` as stored: a tab a space; control characters, lone surrogates and
    :data:`ZERO_WIDTH` characters dropped; then NFC (dropping first lets a mark that was
    kept from its letter by an invisible character compose with it)."""
    kept = "".join(c for c in text.replace("\t", " ")
                   if c not in ZERO_WIDTH and unicodedata.category(c) not in _DROPPED_CATEGORIES)
    return unicodedata.normalize("NFC", kept)


def normalise_sentence(text: str) -> str:
    """A sentence as stored: :func:`normalise_text`, each run of white space one space, none
    at the ends."""
    return " ".join(normalise_text(text).split())


def words(text: str) -> list[str]:
    """The words of ``text``: runs of letters with their combining marks, an apostrophe or a
    hyphen between two letters kept inside (``"didn't see X-rays"`` -> three words)."""
    found: list[str] = []
    current = ""
    inner = ""
    for char in text:
        if is_letter(char):
            current += inner + char
            inner = ""
        elif current and not inner and unicodedata.category(char).startswith("M"):
            current += char
        elif current and not inner and char in _INNER:
            inner = char
        else:
            if current:
                found.append(current)
            current, inner = "", ""
    if current:
        found.append(current)
    return found


def sentence_problem(text: str) -> str | None:
    """What keeps ``text`` (normalised) from being a sentence, as the end of a message
    ("has no letters; ..."), or None when it is one."""
    if text.strip() == STORY_SEPARATOR:
        return (f"is {STORY_SEPARATOR!r}, the story separator of the numbered export; "
                "expected a sentence")
    if not any(is_letter(c) for c in text):
        return "has no letters; expected a sentence in words"
    count = len(words(text))
    if count < MIN_WORDS:
        return (f"has {count} word{'' if count == 1 else 's'}; expected a sentence of at "
                f"least {MIN_WORDS} words (such as 'Sam left.')")
    return None


def _shown(char: str, after_letter: bool) -> str:
    category = unicodedata.category(char)
    hidden = (_ignorable(char) or (category[0] in "CZ" and char != " ")
              or (category[0] == "M" and not after_letter))
    if not hidden:
        return "\\\\" if char == "\\" else char
    point = ord(char)
    return f"\\u{point:04x}" if point <= 0xFFFF else f"\\U{point:08x}"


def quoted(text: str, limit: int = 60) -> str:
    """``text`` in single quotes for a message, cut after ``limit`` characters, with every
    character that shows nothing on its own (fillers, format characters, white space other
    than a space, a mark on no letter) written as its code (``'\\u3164'``)."""
    shown = []
    previous = False
    for char in text[:limit]:
        shown.append(_shown(char, previous))
        previous = is_letter(char) or (previous and unicodedata.category(char)[0] == "M")
    return "'" + "".join(shown) + ("...'" if len(text) > limit else "'")


_LINE_BREAKS = re.compile(r"[\n\r\v\f\x1c-\x1e\x85\u2028\u2029]")
_SENTENCE_END = re.compile(r"""[.!?]+["')\]]*\s+(?=["'(\[]?[A-Z0-9])""")
_SPACES = re.compile(r"\s+")


def split_at_sentence_ends(text: str, abbreviations: tuple[str, ...] = ()) -> list[str]:
    """``text`` cut after each ., ! or ? that is followed by a space and a capital or digit
    (not after one of ``abbreviations``), and at each line break; each piece's white space
    made single spaces, empty pieces dropped."""
    pieces = []
    for line in _LINE_BREAKS.split(text):
        start = 0
        for end in _SENTENCE_END.finditer(line):
            head = line[start:end.start() + 1]
            if any((" " + head).endswith(" " + a) for a in abbreviations):
                continue
            pieces.append(line[start:end.end()])
            start = end.end()
        pieces.append(line[start:])
    return [_SPACES.sub(" ", piece).strip() for piece in pieces if piece.strip()]
