"""The plot graph, the generated corpus, and refusing bad story files."""

from __future__ import annotations

import json
import re
from collections import Counter

import pytest

from agents.stories import (
    default_corpus_path,
    generate_corpus,
    load_corpus,
    load_plot_graph,
    write_corpus,
)
from agents.stories.plot_graph import default_plot_graph_path


@pytest.fixture(scope="module")
def graph():
    return load_plot_graph()


def test_sixteen_core_orderings(graph):
    orderings = graph.legal_orderings()
    assert len(orderings) == 16
    exam_sequences = {tuple(s for s in o if "_" in s and s.split("_")[0] in ("clinic", "doctor"))
                      for o in orderings}
    assert len(exam_sequences) == 6  # c, d, c-fail > d, d-fail > c, both fail in 2 orders
    for order in orderings:
        assert order[0] == "leave_house" and order[-1] == "go_home"
        weak = "pharmacy_weak" in order
        assert weak == ("clinic_failure" in order and "doctor_failure" in order)


def test_shipped_corpus_is_the_generated_one(graph, tmp_path):
    out = tmp_path / "stories.jsonl"
    write_corpus(generate_corpus(graph), out)
    assert out.read_bytes() == default_corpus_path().read_bytes()
    write_corpus(generate_corpus(load_plot_graph()), tmp_path / "again.jsonl")
    assert (tmp_path / "again.jsonl").read_bytes() == out.read_bytes()


def test_corpus_scale_and_no_stealing():
    stories = load_corpus()
    assert len(stories) == 213
    assert len({s.names for s in stories}) == 120
    assert not any("Steal" in e or "Pick" in e for s in stories for e in s.names)
    assert all(e.sentence for s in stories for e in s.events)


def test_fully_told_version_is_the_most_common_of_each_ordering(graph):
    stories = generate_corpus(graph)
    by_ordering: dict[str, Counter] = {}
    for story in stories:
        by_ordering.setdefault(story.ordering, Counter())[story.names] += 1
    assert len(by_ordering) == 16
    for ordering, counts in by_ordering.items():
        full = tuple(e for e, _ in graph.events_of(tuple(ordering.split(" > "))))
        top, top_count = counts.most_common(1)[0]
        assert top == full and all(c < top_count for n, c in counts.items() if n != full)


def test_optional_events_are_skipped_by_about_thirty_percent(graph):
    stories = generate_corpus(graph)
    for event in graph.optional_events:
        could = [s for s in stories
                 if any(e == event for scene in s.ordering.split(" > ")
                        for e, _ in graph.scenes[scene])]
        skipped = sum(event not in s.names for s in could) / len(could)
        assert 0.2 < skipped < 0.4, (event, skipped)


@pytest.mark.parametrize(("line", "message"), [
    ("not json", r"line 2: not a JSON object"),
    ('{"events": []}', r"line 2: the story is empty"),
    ('{"events": [["Leave House", "x"], ["Rob Bank", "y"]]}',
     r"line 2: event 2 'Rob Bank' is not a known event"),
    ('{"story": 1}', r'line 2: expected an object with an "events" list'),
    ('{"events": [["Leave House"]]}', r"line 2: event 1 must be"),
])
def test_bad_story_files_are_refused_with_their_line(tmp_path, line, message):
    good = json.dumps({"events": [["Leave House", "I left."], ["Go Home", "Back."]]})
    path = tmp_path / "bad.jsonl"
    path.write_text(good + "\n" + line + "\n")
    with pytest.raises(ValueError, match=message):
        load_corpus(path)


def test_an_illegal_telling_is_refused(tmp_path):
    text = default_plot_graph_path().read_text().replace(
        'order = ["leave_house", "clinic_success", "bank", "pharmacy_strong", "go_home"]',
        'order = ["leave_house", "clinic_success", "bank", "pharmacy_weak", "go_home"]', 1)
    path = tmp_path / "graph.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match="is not a legal ordering"):
        load_plot_graph(path)


def test_a_bad_plot_graph_is_refused_naming_the_file_the_line_and_the_field(tmp_path):
    shipped = default_plot_graph_path().read_text(encoding="utf-8")
    path = tmp_path / "graph.toml"
    path.write_text(re.sub(r"(?m)^required = \[", 'required = ["nowhere", ', shipped, count=1),
                    encoding="utf-8")
    line = next(n for n, text in enumerate(path.read_text().splitlines(), start=1)
                if text.startswith("required = "))
    with pytest.raises(ValueError, match=rf"graph\.toml: line {line}: constraints\.required: "
                                         r"names unknown scene\(s\) \['nowhere'\]"):
        load_plot_graph(path)
    path.write_text(shipped + '\n[[tellings]]\norder = ["bank"]\nstorytellers = 1\n',
                    encoding="utf-8")
    with pytest.raises(ValueError, match=r"line \d+: tellings\[\d+\]\.order: tellings #\d+ "
                                         r"\['bank'\] is not a legal ordering"):
        load_plot_graph(path)
