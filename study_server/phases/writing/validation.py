"""What a written story may be: the writing phase's design settings and its rules for lines
(the validation of what a participant writes, run by :mod:`.steps` before anything is stored).

A story is one simple sentence per line. A draft (saved as the participant types) may hold
empty or unfinished lines, but never more lines than a story may have nor a line longer
than a sentence may be; a submitted story has between ``min_sentences`` and
``max_sentences`` non-empty lines, each one sentence. Every line is normalised as the story
reader normalises what it reads (:mod:`agents.story_learning.sentence_text`: control
characters, lone surrogates and zero-width characters dropped, a tab a space, NFC), and
nothing else is changed: markup is kept as the text it is, to be shown escaped. A line break
inside a line is refused, since the numbered export is one sentence per line. A submitted
line that is not a sentence is refused, naming the line (its place among the lines sent) and
what is wrong: it has no letters (".", "3", Hangul fillers, marks, invisible characters),
fewer than :data:`~agents.story_learning.sentence_text.MIN_WORDS` words ("a"), or it is the
numbered export's story separator ``###``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from agents.story_learning.sentence_text import (
    MIN_WORDS,
    normalise_sentence,
    normalise_text,
    quoted,
    sentence_problem,
    split_at_sentence_ends,
)
from study_server.journey_states import MAX_BODY_BYTES

__all__ = [
    "MAX_SENTENCES",
    "WritingDesign",
    "check_draft",
    "check_story",
    "split_sentences",
    "writing_settings",
]

MAX_SENTENCES = 99
"""The most sentences a design may allow: sentence ids are ``story * 100 + line``."""
_LINE_BREAKS = re.compile(r"[\n\r\v\f\x1c-\x1e\x85\u2028\u2029]")


@dataclass(frozen=True)
class WritingDesign:
    """The ``[writing]`` section of a design."""

    prompt: str
    """What to write about (one short paragraph)."""
    instructions: str
    """How to write it (paragraphs separated by a blank line)."""
    example: tuple[str, ...]
    """The worked example, one sentence per line."""
    min_sentences: int
    max_sentences: int
    max_sentence_chars: int
    abbreviations: tuple[str, ...]
    """Words ending in a full stop that do not end a sentence ("Dr.")."""

    def limits(self) -> dict[str, Any]:
        """The limits, as the page and its script read them."""
        return {"min_sentences": self.min_sentences, "max_sentences": self.max_sentences,
                "max_sentence_chars": self.max_sentence_chars,
                "abbreviations": list(self.abbreviations), "min_words": MIN_WORDS}


def writing_settings(values: dict[str, Any]) -> tuple[WritingDesign, list[str]]:
    """The ``writing.*`` design values -> (settings, errors across fields)."""
    low, high = values["writing.min_sentences"], values["writing.max_sentences"]
    chars = values["writing.max_sentence_chars"]
    errors = []
    if high < low:
        errors.append(f"writing.max_sentences: {high!r} is below writing.min_sentences "
                      f"{low!r}; expected at least as many")
    most = (MAX_BODY_BYTES - 1024) // 4  # UTF-8 takes at most 4 bytes a character
    if high * chars > most:
        errors.append(f"writing.max_sentence_chars: {high} sentences of {chars} characters "
                      f"exceed one request; expected max_sentences x max_sentence_chars at "
                      f"most {most}")
    example = tuple(line.strip() for line in values["writing.example"].strip().splitlines()
                    if line.strip())
    return WritingDesign(
        prompt=values["writing.prompt"].strip(),
        instructions=values["writing.instructions"].strip(),
        example=example,
        min_sentences=low,
        max_sentences=high,
        max_sentence_chars=chars,
        abbreviations=tuple(values["writing.abbreviations"]),
    ), errors


def split_sentences(text: str, abbreviations: tuple[str, ...] = ()) -> list[str]:
    """``text``'s sentences by the one rule of where a sentence ends
    (:func:`agents.story_learning.sentence_text.split_at_sentence_ends`)."""
    return split_at_sentence_ends(text, abbreviations)


def _lines(value: Any) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ValueError(f"lines {_short(value)} are not valid; expected a list of strings, "
                         "one sentence each")
    for number, line in enumerate(value, start=1):
        if _LINE_BREAKS.search(line):
            raise ValueError(f"line {number} holds a line break; expected one sentence per "
                             "line")
    return [normalise_text(v) for v in value]


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _check_line(number: int, line: str, design: WritingDesign) -> None:
    if len(line) > design.max_sentence_chars:
        raise ValueError(f"line {number} has {len(line)} characters; expected at most "
                         f"{design.max_sentence_chars} (one simple sentence)")


def check_draft(value: Any, design: WritingDesign) -> list[str]:
    """A draft's lines as stored; ``ValueError`` saying which line is wrong and why."""
    lines = _lines(value)
    if len(lines) > design.max_sentences:
        raise ValueError(f"the draft has {len(lines)} lines; expected at most "
                         f"{design.max_sentences}")
    for number, line in enumerate(lines, start=1):
        _check_line(number, line, design)
    return lines


def check_story(value: Any, design: WritingDesign) -> list[str]:
    """A submitted story's sentences (empty lines dropped, spaces tidied); ``ValueError``
    saying what is wrong, naming the line by its place among the lines sent."""
    lines = [(number, normalise_sentence(line))
             for number, line in enumerate(check_draft(value, design), start=1)]
    numbered = [(number, line) for number, line in lines if line]
    if len(numbered) < design.min_sentences:
        raise ValueError(f"the story has {len(numbered)} sentence"
                         f"{'' if len(numbered) == 1 else 's'}; expected at least "
                         f"{design.min_sentences}, one per line")
    for number, line in numbered:
        problem = sentence_problem(line)
        if problem is not None:
            raise ValueError(f"line {number} ({quoted(line)}) {problem}")
        if len(split_sentences(line, design.abbreviations)) > 1:
            raise ValueError(f"line {number} ({quoted(line)}) holds more than one "
                             "sentence; expected one sentence per line")
    return [line for _, line in numbered]
