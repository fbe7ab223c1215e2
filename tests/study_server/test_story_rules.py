"""The writing phase's rules for lines, its design section, and the migration that adds its
table to a database made before it."""

from __future__ import annotations

import pytest
from sqlalchemy import inspect, select

from study_server.design import DesignError, load_design, parse_design
from study_server.phases.writing.validation import check_draft, check_story, split_sentences
from study_server.storage.db import create_study_engine, now_iso, sqlite_url
from study_server.storage.schema import SCHEMA_VERSION, init_db, metadata
from study_server.storage.tables import schema_version

ABBREVIATIONS = ("Dr.", "Mrs.", "e.g.")


@pytest.mark.parametrize(("text", "expected"), [
    ("Sam woke up. Sam went out! Was it late? Yes.",
     ["Sam woke up.", "Sam went out!", "Was it late?", "Yes."]),
    ("Sam saw Dr. Lee. Mrs. Lee paid.", ["Sam saw Dr. Lee.", "Mrs. Lee paid."]),
    ('Sam said "Go." Then Sam went.', ['Sam said "Go."', "Then Sam went."]),
    ("Sam paid 3.50 dollars. 2 pills were left.", ["Sam paid 3.50 dollars.",
                                                  "2 pills were left."]),
    ("one\n\ntwo\r\nthree\u2028four", ["one", "two", "three", "four"]),
    ("Sam went home... and slept.", ["Sam went home... and slept."]),
    ("   ", []),
])
def test_split_sentences(text, expected):
    assert split_sentences(text, ABBREVIATIONS) == expected


def test_lines_are_normalised_as_the_story_reader_normalises():
    design = load_design().phase_settings["writing"]
    assert check_draft(["a\tb\x00c\x1bd\x7fe\x9f<i>f</i>", "Cafe\u0301", "a\ud800b\U0001f600",
                        "home\u200b."], design) == ["a bcde<i>f</i>", "Caf\u00e9",
                                                    "ab\U0001f600", "home."]


def test_check_story_tidies_spaces_and_drops_empty_lines():
    design = load_design().phase_settings["writing"]
    lines = ["  Sam  woke up. ", "", "Sam went out.", "Sam paid.", "\t", "Sam ate.", "Sam slept."]
    assert check_story(lines, design) == ["Sam woke up.", "Sam went out.", "Sam paid.",
                                          "Sam ate.", "Sam slept."]


@pytest.mark.parametrize(("line", "message"), [
    (".", "line 3 ('.') has no letters; expected a sentence in words"),
    ("a", "line 3 ('a') has 1 word; expected a sentence of at least 2 words"),
    ("\u3164\u3164", "line 3 ('\\u3164\\u3164') has no letters"),
    ("\u0301", "line 3 ('\\u0301') has no letters"),
    ("###", "line 3 ('###') is '###', the story separator of the numbered export"),
    ("Sam paid. Sam left.", "line 3 ('Sam paid. Sam left.') holds more than one sentence"),
])
def test_a_line_that_is_no_sentence_is_named_by_its_place(line, message):
    design = load_design().phase_settings["writing"]
    lines = ["Sam woke up.", "", line, "Sam went out.", "Sam paid.", "Sam ate.", "Sam slept."]
    with pytest.raises(ValueError) as caught:
        check_story(lines, design)
    assert message in str(caught.value)


def test_zero_width_lines_are_empty_lines():
    design = load_design().phase_settings["writing"]
    with pytest.raises(ValueError, match="the story has 0 sentences; expected at least 5"):
        check_story(["\u200b", "\ufeff\u200d", " \u2060 "] * 2, design)


def test_the_default_writing_section():
    design = load_design().phase_settings["writing"]
    assert design.prompt.startswith("Write a story about Sam")
    assert len(design.example) == 10
    assert all(len(split_sentences(s, design.abbreviations)) == 1 for s in design.example)
    assert (design.min_sentences, design.max_sentences) == (5, 30)


@pytest.mark.parametrize(("toml", "expected"), [
    ("min_sentences = 1", "writing.min_sentences: 1 is not valid; expected a whole number "
                          "from 2 to 99"),
    ("max_sentences = 100", "writing.max_sentences: 100 is not valid"),
    ("min_sentences = 8\nmax_sentences = 6",
     "writing.max_sentences: 6 is below writing.min_sentences 8"),
    ("max_sentence_chars = 500", "writing.max_sentence_chars: 30 sentences of 500 characters "
                                 "exceed one request"),
    ("max_sentence_chars = 12.5", "writing.max_sentence_chars: 12.5 is not valid"),
    ('prompt = "  "', "writing.prompt: '  ' is not valid; expected a non-empty string"),
    ('abbreviations = ["Dr"]', "writing.abbreviations: ['Dr'] is not valid"),
    ("sentences = 3", "writing.sentences: unknown field; expected one of prompt"),
])
def test_a_bad_writing_field_is_named(toml, expected):
    with pytest.raises(DesignError) as caught:
        parse_design(f"[writing]\n{toml}\n", "bad.toml")
    assert expected in str(caught.value)


@pytest.mark.parametrize("old_version", [1, 2])
def test_an_older_database_gains_the_stories_table(tmp_path, old_version):
    engine = create_study_engine(sqlite_url(tmp_path / "old.sqlite3"))
    old_tables = [t for name, t in metadata.tables.items() if name != "stories"]
    with engine.begin() as connection:
        metadata.create_all(connection, tables=old_tables)
        connection.execute(schema_version.insert().values(version=old_version,
                                                          applied_at=now_iso()))
    assert "stories" not in inspect(engine).get_table_names()
    assert init_db(engine) == SCHEMA_VERSION >= 3
    assert "stories" in inspect(engine).get_table_names()
    with engine.connect() as connection:
        versions = connection.scalars(select(schema_version.c.version)).all()
    assert versions == list(range(old_version, SCHEMA_VERSION + 1))
    assert init_db(engine) == SCHEMA_VERSION  # again: nothing to do
    engine.dispose()


def test_the_shipped_story_writing_design():
    from importlib import resources

    path = resources.files("study_server").joinpath("story_writing_study.toml")
    design = load_design(str(path))
    assert design.phases == ("writing",)
    assert "write one short story" in design.consent_text
    assert (design.completion_code, design.early_code) == ("STORY-DONE", "STORY-EARLY")
    assert design.phase_settings["writing"] == load_design().phase_settings["writing"]
