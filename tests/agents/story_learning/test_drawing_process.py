"""The plot graph drawn in a child process: the same bytes as drawn here, every format in one
child, a failure in the child raised here, closed for good; and through the pipeline, which
draws the formats the child does not."""

import os
from pathlib import Path

import pytest

from agents.stories import load_corpus
from agents.story_learning.drawing import GraphOutline, draw_outline, draw_plot_graph_formats
from agents.story_learning.drawing_process import DrawingProcess
from agents.story_learning.known_events import clustering_of_corpus
from agents.story_learning.ordering import learn_plot_graph


@pytest.fixture(scope="module")
def graph():
    return learn_plot_graph(clustering_of_corpus(load_corpus(), "shipped corpus"))


def test_the_child_draws_the_same_bytes_as_this_process(graph):
    expected = draw_plot_graph_formats(graph)
    with DrawingProcess() as painter:
        child = painter._worker.pid
        pending = painter.submit(graph)
        assert pending.formats == ("png", "svg")
        pictures = pending.wait()
        assert painter.submit(graph).wait() == pictures  # a second graph, the same child
        assert Path(f"/proc/{child}").exists() and child != os.getpid()
    assert set(pictures) == {"png", "svg"}
    assert pictures == expected
    assert not Path(f"/proc/{child}").exists()  # closed: the child has ended
    with pytest.raises(ValueError, match="has been closed"):
        painter.submit(graph)


def test_the_outline_draws_what_the_graph_draws(graph):
    assert draw_outline(GraphOutline.of(graph), ("svg",)) == draw_plot_graph_formats(
        graph, ("svg",))


def test_a_failure_in_the_child_is_raised_here(graph):
    with DrawingProcess(("svg",)) as painter:
        outline = GraphOutline.of(graph)
        wait = painter._worker.submit(draw_outline, outline, ("gif",))
        with pytest.raises(RuntimeError, match="the plot graph's drawing failed: "
                                               "ValueError: picture format 'gif'"):
            wait()
        assert painter.submit(graph).wait().keys() == {"svg"}  # the child goes on
    with pytest.raises(ValueError, match="picture format 'gif'"):
        DrawingProcess(("png", "gif"))


@pytest.mark.parametrize("formats", [("png",), ("png", "svg")])
def test_the_pipeline_writes_the_pictures_the_child_drew_and_draws_the_rest(
        graph, tmp_path, formats):
    from agents.story_learning.output_folder import write_output_folder
    from agents.story_learning.pipeline import learn_stories

    clustering = graph.clustering
    with DrawingProcess(formats) as painter:
        learned = learn_stories(clustering.corpus, clustering=clustering, describe=False,
                                check_agent=False, vectors="lexical", painter=painter)
        assert learned.pictures.formats == formats
        out = write_output_folder(learned, tmp_path / "out")
    again = tmp_path / "again"
    assert write_output_folder(learned, again) == again  # the child's pictures, kept
    alone = write_output_folder(learn_stories(clustering.corpus, clustering=clustering,
                                              describe=False, check_agent=False,
                                              vectors="lexical"), tmp_path / "alone")
    for name in ("plot_graph.png", "plot_graph.svg"):
        assert (out / name).read_bytes() == (alone / name).read_bytes()
        assert (tmp_path / "again" / name).read_bytes() == (alone / name).read_bytes()
