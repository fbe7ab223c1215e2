"""Reading written stories: every format, auto detection, and each kind of bad file."""

from __future__ import annotations

import json

import pytest

from agents.story_learning.numbered_format import untagged
from agents.story_learning.reading import (
    StoryFormatError,
    detect_format,
    quotes_mended,
    read_stories,
    read_stories_text,
    single_sentence_stories,
    split_sentences,
)

NUMBERED = """\
10 Ana walked into the shop.
11 Ana bought bread.
###
20 Ben walked into the shop.
21 Ben paid for milk.
22 Ben went home.
###
"""


def texts(corpus):
    return [[s.text for s in story.sentences] for story in corpus.stories]


def test_numbered_keeps_ids_and_stories():
    corpus = read_stories_text(NUMBERED, "<test>")
    assert texts(corpus) == [["Ana walked into the shop.", "Ana bought bread."],
                             ["Ben walked into the shop.", "Ben paid for milk.", "Ben went home."]]
    assert [s.id for s in corpus.sentences()] == ["10", "11", "20", "21", "22"]
    assert [s.story for s in corpus.sentences()] == ["1", "1", "2", "2", "2"]
    assert [s.position for s in corpus.stories[1].sentences] == [0, 1, 2]
    assert corpus.source == "<test>"


def test_numbered_part_of_speech_tagged_sentences_are_read_as_their_words():
    text = ("1 Ana/NNP walk/VB into/IN the/DT shop/NN ./.\n"
            "2 She/PRP did/VBD n't/RB pay/VB ,/, sadly/RB ./.\n"
            "3 He/PRP said/VBD ``/`` hi/UH ''/'' -LRB-/-LRB- twice/RB -RRB-/-RRB- ./.\n"
            "4 Ana/NNP paid/VBD and/or left.\n###\n")
    corpus = read_stories_text(text, "<test>")
    assert texts(corpus) == [["Ana walk into the shop.", "She didn't pay, sadly.",
                              'He said "hi" (twice).', "Ana/NNP paid/VBD and/or left."]]
    assert untagged("I paid and/or left.") == "I paid and/or left."
    assert untagged("Tom/NNP paid/VBD 5/CD dollars/NNS") == "Tom paid 5 dollars"
    assert untagged("Tom/XYZ paid/VBD") == "Tom/XYZ paid/VBD"  # not a Penn tag


def test_plain_one_sentence_a_line_and_paragraphs():
    text = ("I left home.\nI walked to the bank.\n\n###\n"
            "Maria went out. She took some cash. Then she went home!\n\n"
            "Tom walked to the pharmacy and\nbought the pills.\n")
    corpus = read_stories_text(text, "<test>", "plain")
    assert texts(corpus) == [["I left home.", "I walked to the bank."],
                             ["Maria went out.", "She took some cash.", "Then she went home!"],
                             ["Tom walked to the pharmacy and bought the pills."]]
    assert [s.id for s in corpus.stories[1].sentences] == ["2.1", "2.2", "2.3"]


def test_short_lines_typed_in_lower_case_without_full_stops_stay_sentences():
    """A hard-wrapped paragraph breaks where the next word would not fit; lines typed one
    step each, in lower case and without a full stop, do not."""
    typed = ("dropped the car at home and walked out\nwent to the bank\ngot forty bucks\n"
             "then the pharmacy, bought the meds\nhome by noon")
    wrapped = ("Sam left his flat early in the morning and walked all the way\n"
               "to the clinic, where a nurse examined him and wrote him a\n"
               "prescription. He went home.")
    corpus = read_stories_text(typed + "\n\n" + wrapped, "<test>", "plain")
    assert texts(corpus) == [
        ["dropped the car at home and walked out", "went to the bank", "got forty bucks",
         "then the pharmacy, bought the meds", "home by noon"],
        ["Sam left his flat early in the morning and walked all the way to the clinic, where "
         "a nurse examined him and wrote him a prescription.", "He went home."]]


def test_splitter_keeps_abbreviations_whole():
    assert split_sentences("Dr. Lee examined Ana. She left.") == ["Dr. Lee examined Ana.",
                                                                  "She left."]


def test_a_quotation_mark_goes_with_the_sentence_it_opens():
    """The sentencizer leaves a quotation's opening mark at the end of the sentence before
    it; the sentences keep their own marks, straight or curly."""
    assert split_sentences('He raised his axe. "I will go," he said. Then he left.') == [
        "He raised his axe.", '"I will go," he said.', "Then he left."]
    assert split_sentences("The nurse frowned. \u201cYou need rest.\u201d I left.") == [
        "The nurse frowned.", "\u201cYou need rest.\u201d", "I left."]
    assert split_sentences('She said, "No prescription." He went home.') == [
        'She said, "No prescription."', "He went home."]


def test_a_sentence_goes_on_after_a_quoted_question():
    """A quotation that ends in its own mark (a question, say) ends no sentence when the
    words after it go on in lower case."""
    assert split_sentences('I asked "Can I have some?" and she said no. I left.') == [
        'I asked "Can I have some?" and she said no.', "I left."]
    assert quotes_mended(['She shouted "Stop!"', "He stopped."]) == [
        'She shouted "Stop!"', "He stopped."]
    assert quotes_mended(['I nodded. "']) == ['I nodded. "']


def test_jsonl_text_and_sentences():
    lines = [json.dumps({"id": "a", "text": "Ana went out. Ana came back."}),
             "",
             json.dumps({"id": 7, "sentences": ["Ben went out.", "  ", "Ben came back."]})]
    corpus = read_stories_text("\n".join(lines), "<test>")
    assert [story.id for story in corpus.stories] == ["a", "7"]
    assert texts(corpus) == [["Ana went out.", "Ana came back."],
                             ["Ben went out.", "Ben came back."]]
    assert [s.id for s in corpus.stories[1].sentences] == ["7.1", "7.2"]


@pytest.mark.parametrize(("text", "expected"), [
    (NUMBERED, "numbered"), ('{"id": 1, "text": "x"}\n', "jsonl"),
    ("Ana went out.\nAna came back.\n", "plain"),
    ("3 friends went out.\nThey came back.\nThey slept.\n", "plain"),
])
def test_detect_format(text, expected):
    assert detect_format(text) == expected


def test_single_sentence_story_is_kept_and_reported():
    corpus = read_stories_text("Ana went out.\n\nBen went out.\nBen came back.\n", "<t>")
    assert texts(corpus)[0] == ["Ana went out."]
    assert single_sentence_stories(corpus) == ["1"]


def test_not_utf8_names_line_and_byte(tmp_path):
    path = tmp_path / "stories.txt"
    path.write_bytes(b"1 Ana went out.\n2 Ana paid 5 " + b"\xe9uros.\n###\n")
    with pytest.raises(StoryFormatError) as info:
        read_stories(path)
    assert (info.value.line, info.value.offset) == (2, 29)
    assert "line 2, byte 29" in str(info.value) and str(path) in str(info.value)


@pytest.mark.parametrize("text", ["", "  \n\n\t\n", "###\n###\n"])
def test_empty_file(text):
    with pytest.raises(StoryFormatError, match="empty|no story") as info:
        read_stories_text(text, "<t>", "plain" if text.startswith("#") else "auto")
    assert info.value.source == "<t>"


def test_duplicate_id_numbered():
    with pytest.raises(StoryFormatError, match="duplicate sentence id '11' .first on line 2") \
            as info:
        read_stories_text(NUMBERED.replace("20 Ben", "11 Ben"), "<t>")
    assert info.value.line == 4


def test_duplicate_id_jsonl():
    text = '{"id": "a", "text": "x."}\n{"id": "b", "text": "y."}\n{"id": "a", "text": "z."}\n'
    with pytest.raises(StoryFormatError, match="duplicate story id 'a'") as info:
        read_stories_text(text, "<t>")
    assert info.value.line == 3


def test_numbered_line_without_id():
    text = NUMBERED.replace("21 Ben paid for milk.", "Ben paid for milk.")
    with pytest.raises(StoryFormatError, match="expected '<id> <sentence>'") as info:
        read_stories_text(text, "<t>")
    assert info.value.line == 5 and "line 5" in str(info.value)


def test_jsonl_bad_record():
    with pytest.raises(StoryFormatError, match="line 2: not a JSON object"):
        read_stories_text('{"id": 1, "text": "x."}\n{"id": 2, \n', "<t>")
    with pytest.raises(StoryFormatError, match='needs "text"'):
        read_stories_text('{"id": 1, "sentences": [1, 2]}\n', "<t>")


def test_unknown_format():
    with pytest.raises(ValueError, match="unknown story format 'csv'"):
        read_stories_text(NUMBERED, "<t>", "csv")


def test_shipped_free_text_corpus_reads():
    corpus = read_stories("agents/data/pharmacy_world_stories.txt")
    assert len(corpus.stories) >= 60
    assert all(s.text and s.text[0].isupper() or s.text[0].isdigit()
               for s in corpus.sentences())
