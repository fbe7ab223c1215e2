"""The learned plot graph: its nodes, the clean corpus it allows, its file and its picture."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from collections import Counter

import pytest

from agents.stories import Story, StoryEvent, generate_corpus, load_corpus, load_plot_graph
from agents.story_learning.drawing import draw_plot_graph, layers
from agents.story_learning.known_events import clustering_of_corpus
from agents.story_learning.learned_graph import tellings_of
from agents.story_learning.ordering import learn_plot_graph
from agents.tree import TrajectoryTree


@pytest.fixture(scope="module")
def shipped():
    stories = load_corpus()
    return stories, learn_plot_graph(clustering_of_corpus(stories, "shipped corpus"))


def _story(*names: str) -> Story:
    return Story(tuple(StoryEvent(n, n.lower() + ".") for n in names))


def test_the_shipped_corpus_is_allowed_whole_and_a_second_telling_is_its_own_node(shipped):
    stories, graph = shipped
    assert len(graph.kept) == len(stories) and not graph.dropped
    names = {n.name for n in graph.nodes}
    assert {"Get Examined (2)", "Not Receive Prescription (2)"} <= names
    second = graph.node("Get Examined (2)")
    assert (second.event, second.telling) == ("Get Examined", 2)
    assert [s.names for s in graph.clean_corpus()] == [s.names for s in stories]


def test_the_written_graph_enumerates_the_clean_corpus(shipped, tmp_path):
    stories, graph = shipped
    path = tmp_path / "plot_graph.toml"
    path.write_text(graph.to_toml())
    reread = load_plot_graph(path)
    assert reread.untold_orderings == "allowed"
    generated = generate_corpus(reread)
    assert Counter(s.names for s in generated) == Counter(s.names for s in stories)
    assert (TrajectoryTree.from_stories([s.names for s in generated]).n_nodes
            == TrajectoryTree.from_stories([s.names for s in stories]).n_nodes)
    # Scenes every story tells are required; a telling that skips another stays legal, an
    # inverted one does not (precedence is transitive).
    assert {"get_examined", "go_to_pharmacy", "go_home"} <= reread.required
    first = reread.tellings[0].order
    assert "leave_bank" in first and "leave_bank" not in reread.required
    assert reread.is_legal(tuple(s for s in first if s != "leave_bank"))
    assert not reread.is_legal(tuple(reversed(first)))


def test_a_story_one_telling_breaks_is_kept_without_it_and_others_are_dropped():
    # Steal is told with Pay in 1 of its 11 stories: at most exclusion_together (0.1).
    good = [_story("Leave", "Bank", "Pay", "Home")] * 14 + [_story("Leave", "Bank", "Steal",
                                                                   "Home")] * 10
    misordered = _story("Leave", "Home", "Bank", "Pay")
    both = _story("Leave", "Bank", "Pay", "Steal", "Home")
    reversed_ = _story("Home", "Pay", "Bank", "Leave")
    graph = learn_plot_graph(clustering_of_corpus([*good, misordered, both, reversed_]))
    assert {frozenset(("Pay", "Steal"))} == {ex.events for ex in graph.exclusions}
    # one telling against the order or an exclusion: the story is kept without it
    left_out = {o.story: (o.node, o.reason) for o in graph.left_out}
    assert left_out == {
        "25": ("Home", "tells 'Home' before 'Bank', against the learned order 'Bank' -> 'Home'"),
        "26": ("Steal", "tells both 'Pay' and 'Steal', which exclude each other"),
    }
    kept = {k.story: k.nodes for k in graph.kept}
    assert kept["25"] == ("Leave", "Bank", "Pay") and kept["26"] == ("Leave", "Bank", "Pay",
                                                                      "Home")
    # no one telling left out makes the reversed story respect the order
    dropped = {d.story: d.reason for d in graph.dropped}
    assert dropped == {
        "27": "tells 'Home' before 'Pay', against the learned order 'Pay' -> 'Home'"}
    assert len(graph.kept) == 26


def test_consecutive_sentences_of_one_event_are_one_telling():
    clustering = clustering_of_corpus([_story("Leave", "Bank", "Bank", "Home", "Bank")])
    (told,) = tellings_of(clustering).values()
    assert [t.node for t in told] == ["Leave", "Bank", "Home", "Bank (2)"]
    assert told[1].text == "bank. bank."


def test_layers_follow_the_longest_path():
    assert layers(["a", "b", "c", "d"], frozenset({("a", "b"), ("b", "c"), ("a", "c")})) == {
        "a": 0, "b": 1, "c": 2, "d": 0}


def test_pictures_are_png_and_svg(shipped):
    _, graph = shipped
    png = draw_plot_graph(graph, "png")
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    svg = draw_plot_graph(graph, "svg")
    root = ElementTree.fromstring(svg)
    assert root.tag.endswith("svg")
    assert draw_plot_graph(graph, "svg") == svg  # deterministic
    with pytest.raises(ValueError, match="'gif'"):
        draw_plot_graph(graph, "gif")


def test_a_telling_told_in_too_few_stories_is_left_out():
    stories = [_story("Leave", "Bank", "Home")] * 9 + [_story("Leave", "Bank", "Home", "Bank")]
    graph = learn_plot_graph(clustering_of_corpus(stories))
    assert graph.rare == {"Bank (2)": 1}
    # no order is learned for it, so it constrains nothing, and its story keeps it
    assert "Bank (2)" in {n.name for n in graph.nodes}
    assert not any("Bank (2)" in pair for pair in graph.links)
    assert len(graph.kept) == 10 and graph.kept[-1].nodes == ("Leave", "Bank", "Home", "Bank (2)")
    assert [e.event for e in graph.clean_corpus()[-1].events] == ["Leave", "Bank", "Home", "Bank"]
