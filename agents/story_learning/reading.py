"""Reading stories as people write them: plain text, the numbered format, JSONL.

Formats (``format=``):

- ``plain``: stories separated by a blank line or a line ``###``. Inside a story every line
  ends a sentence, and a line holding several sentences (a paragraph) is split by spaCy's
  rule-based sentence splitter (``sentencizer``; a punctuation rule when spaCy is absent).
  A line that starts in lower case continues the line before it in a hard-wrapped paragraph
  (a story whose every such break is where the next word would not have fitted in its
  longest line), not in lines typed one step each without full stops.
  Sentence ids are ``<story>.<n>``, stories are numbered 1, 2, ... in file order.
- ``numbered``: the format of the public crowd corpora: each line ``<id> <sentence>``, every
  story ended by a line ``###``. Ids are kept as given; stories are numbered 1, 2, ... A
  sentence published part-of-speech tagged ("Ana/NNP pay/VB ./.") is read as its words
  (:func:`~agents.story_learning.numbered_format.untagged`).
- ``jsonl``: one story a line, ``{"id": ..., "text": "..."}`` (split as in ``plain``) or
  ``{"id": ..., "sentences": ["...", ...]}``; sentence ids ``<story id>.<n>``.
- ``auto``: ``jsonl`` when the first non-blank character is ``{``; ``numbered`` when most
  non-blank lines start with a number and a space; ``plain`` otherwise.

Every sentence's text is normalised as the writing phase stores it
(:func:`agents.story_learning.sentence_text.normalise_sentence`: NFC, zero-width characters
dropped, white space tidied); a sentence left empty by that is dropped.

Bad input raises :class:`StoryFormatError`, naming the source, the line (1-based) and, for
text that is not UTF-8, the byte offset.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterable
from functools import cached_property
from pathlib import Path

from agents.story_learning.numbered_format import NUMBERED_LINE, STORY_SEPARATOR, untagged
from agents.story_learning.sentence_text import normalise_sentence, split_at_sentence_ends
from agents.story_learning.written import Sentence, WrittenCorpus, WrittenStory
from agents.text_files import byte_position

__all__ = ["FORMATS", "StoryFormatError", "detect_format", "read_stories", "read_stories_text",
           "quotes_mended", "single_sentence_stories", "split_sentences"]

FORMATS = ("auto", "plain", "numbered", "jsonl")
"""The values ``format=`` accepts."""


class StoryFormatError(ValueError):
    """A story file that cannot be read; says where."""

    def __init__(self, message: str, *, source: str, line: int | None = None,
                 offset: int | None = None) -> None:
        self.source = source
        self.line = line
        self.offset = offset
        where = source
        if line is not None:
            where += f", line {line}"
        if offset is not None:
            where += f", byte {offset}"
        super().__init__(f"{where}: {message}")


def read_stories(path: str | Path, format: str = "auto") -> WrittenCorpus:
    """Every story of the file at ``path`` (UTF-8), in the given or detected format."""
    path = Path(path)
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line, _ = byte_position(data, error.start)
        raise StoryFormatError(f"not UTF-8 text (byte {data[error.start]:#04x}); save the "
                               "file as UTF-8", source=str(path), line=line,
                               offset=error.start) from None
    return read_stories_text(text, str(path), format)


def read_stories_text(text: str, source: str, format: str = "auto") -> WrittenCorpus:
    """Every story of ``text``; ``source`` names it in errors and in the corpus."""
    if format not in FORMATS:
        raise ValueError(f"unknown story format {format!r}; expected one of {FORMATS}")
    text = text.removeprefix("\ufeff")
    if not text.strip():
        raise StoryFormatError("the file is empty: expected at least one story",
                               source=source)
    if format == "auto":
        format = detect_format(text)
    reader: Callable[[list[str], str, _Splitter], list[WrittenStory]] = {
        "plain": _read_plain, "numbered": _read_numbered, "jsonl": _read_jsonl}[format]
    # a story all of whose sentences normalise to nothing (zero-width characters) is none
    stories = [s for s in reader(text.splitlines(), source, _Splitter()) if s.sentences]
    if not stories:
        raise StoryFormatError(f"no story with a sentence in it (read as {format})",
                               source=source)
    return WrittenCorpus(stories=tuple(stories), source=source)


def detect_format(text: str) -> str:
    """``jsonl``, ``numbered`` or ``plain``, from the text's look (see the module's doc)."""
    if text.lstrip().startswith("{"):
        return "jsonl"
    lines = [ln for ln in text.splitlines() if ln.strip() and ln.strip() != STORY_SEPARATOR]
    numbered = sum(1 for ln in lines if NUMBERED_LINE.match(ln))
    return "numbered" if lines and numbered * 2 > len(lines) else "plain"


def single_sentence_stories(corpus: WrittenCorpus) -> list[str]:
    """Ids of the stories that tell a single sentence (kept, but worth reporting)."""
    return [story.id for story in corpus.stories if len(story.sentences) == 1]


def split_sentences(paragraph: str) -> list[str]:
    """The sentences of one paragraph, by spaCy's rule-based sentencizer.

    Without spaCy installed: where a sentence ends by the writing phase's rule
    (:func:`~agents.story_learning.sentence_text.split_at_sentence_ends`; weaker: "Dr. Lee"
    is split)."""
    return _Splitter().split(paragraph)


class _Splitter:
    """spaCy's sentencizer, built on first need (one per file read)."""

    @cached_property
    def _nlp(self):
        try:
            # the nlp extra, optional
            import spacy
        except ImportError:
            return None
        nlp = spacy.blank("en")
        nlp.add_pipe("sentencizer")
        return nlp

    def split(self, paragraph: str) -> list[str]:
        paragraph = paragraph.strip()
        if not re.search(r"[.!?][\"')\]]*\s+\S", paragraph):
            return [paragraph] if paragraph else []
        if self._nlp is None:
            return quotes_mended(split_at_sentence_ends(paragraph))
        return quotes_mended([s.text.strip() for s in self._nlp(paragraph).sents
                              if s.text.strip()])


_OPENING = re.compile(r"(?<=[.!?,;:])\s+([\"“‘'])$")
"""A quotation mark that opens the next sentence, left at the end of this one."""
_CLOSED = re.compile(r"[.!?][\"”’']$")
"""A piece that ends where a quotation ends, with the quotation's own full stop, question or
exclamation mark."""


def quotes_mended(pieces: list[str]) -> list[str]:
    """Sentences as split, with their quotation marks where they belong: a mark that opens
    the next sentence goes to it ('He raised his axe. "' and 'I will go," he said.' are
    'He raised his axe.' and '"I will go," he said.'), and a piece that goes on in lower case
    after a quotation that ends in its own mark is one sentence with it ('I asked "Can I
    have some?"' and 'and she said no.')."""
    out: list[str] = []
    for piece in pieces:
        opening = _OPENING.search(out[-1]) if out else None
        if opening:  # the mark the sentence before kept opens this one
            out[-1] = out[-1][:opening.start()]
            piece = opening.group(1) + piece
        if out and piece[:1].islower() and _CLOSED.search(out[-1]):
            out[-1] += " " + piece
        else:
            out.append(piece)
    return out


def _story(story_id: str, texts: Iterable[tuple[str, str]]) -> WrittenStory:
    kept = [(sid, text) for sid, text in ((sid, normalise_sentence(t)) for sid, t in texts)
            if text]
    sentences = tuple(Sentence(id=sid, story=story_id, position=i, text=t)
                      for i, (sid, t) in enumerate(kept))
    return WrittenStory(id=story_id, sentences=sentences)


def _plain_sentences(lines: list[str], splitter: _Splitter) -> list[str]:
    """One story's sentences: lines joined where a line continues the one before. A line
    continues when it starts in lower case after a line that ends no sentence, and the story
    is a hard-wrapped paragraph: every such break is where the next word would not have
    fitted in the story's longest line. Lines typed one step each, in lower case and without
    a full stop, break where their steps end, and stay sentences."""
    stripped = [line.strip() for line in lines]
    width = max(map(len, stripped), default=0)
    breaks = [i for i in range(1, len(stripped)) if stripped[i][:1].islower()
              and not re.search(r"[.!?][\"')\]]*$", stripped[i - 1])]
    wrapped = all(len(stripped[i - 1]) + 1 + len(stripped[i].split(maxsplit=1)[0]) > width
                  for i in breaks)
    joined: list[str] = []
    for i, line in enumerate(stripped):
        if wrapped and i in breaks:
            joined[-1] += " " + line
        else:
            joined.append(line)
    return [s for line in joined for s in splitter.split(line)]


def _read_plain(lines: list[str], source: str, splitter: _Splitter) -> list[WrittenStory]:
    blocks: list[list[str]] = [[]]
    for line in lines:
        if not line.strip() or line.strip() == STORY_SEPARATOR:
            if blocks[-1]:
                blocks.append([])
        else:
            blocks[-1].append(line)
    stories = []
    for block in (b for b in blocks if b):
        story_id = str(len(stories) + 1)
        texts = _plain_sentences(block, splitter)
        stories.append(_story(story_id, ((f"{story_id}.{i + 1}", t)
                                         for i, t in enumerate(texts))))
    return stories


def _read_numbered(lines: list[str], source: str, splitter: _Splitter) -> list[WrittenStory]:
    stories: list[WrittenStory] = []
    current: list[tuple[str, str]] = []
    first_line: dict[str, int] = {}

    def close() -> None:
        if current:
            stories.append(_story(str(len(stories) + 1), list(current)))
            current.clear()

    for number, line in enumerate(lines, start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped == STORY_SEPARATOR:
            close()
            continue
        match = NUMBERED_LINE.match(line)
        if match is None:
            raise StoryFormatError(f"expected '<id> <sentence>' or '###', got {stripped[:60]!r}",
                                   source=source, line=number)
        sentence_id, text = match.groups()
        if sentence_id in first_line:
            raise StoryFormatError(f"duplicate sentence id {sentence_id!r} (first on line "
                                   f"{first_line[sentence_id]})", source=source, line=number)
        first_line[sentence_id] = number
        current.append((sentence_id, untagged(text)))
    close()
    return stories


def _read_jsonl(lines: list[str], source: str, splitter: _Splitter) -> list[WrittenStory]:
    stories: list[WrittenStory] = []
    first_line: dict[str, int] = {}
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            raise StoryFormatError(f"not a JSON object: {error.msg}", source=source,
                                   line=number) from None
        if not isinstance(record, dict) or "id" not in record:
            raise StoryFormatError('expected {"id": ..., "text": ...} or {"id": ..., '
                                   f'"sentences": [...]}}, got {line.strip()[:60]!r}',
                                   source=source, line=number)
        story_id = str(record["id"])
        if story_id in first_line:
            raise StoryFormatError(f"duplicate story id {story_id!r} (first on line "
                                   f"{first_line[story_id]})", source=source, line=number)
        first_line[story_id] = number
        if isinstance(record.get("sentences"), list) and all(
                isinstance(s, str) for s in record["sentences"]):
            texts = [s.strip() for s in record["sentences"] if s.strip()]
        elif isinstance(record.get("text"), str):
            texts = _plain_sentences([ln for ln in record["text"].splitlines() if ln.strip()],
                                    splitter)
        else:
            raise StoryFormatError(f'story {story_id!r} needs "text" (a string) or '
                                   '"sentences" (a list of strings)', source=source,
                                   line=number)
        if texts:
            stories.append(_story(story_id, ((f"{story_id}.{i + 1}", t)
                                             for i, t in enumerate(texts))))
    return stories
