"""Stories: the Pharmacy World plot graph, its legal orderings, and the clean story corpus."""

from agents.stories.corpus import (
    Story,
    StoryEvent,
    default_corpus_path,
    generate_corpus,
    load_corpus,
    write_corpus,
)
from agents.stories.plot_graph import PlotGraph, default_plot_graph_path, load_plot_graph

__all__ = [
    "PlotGraph",
    "Story",
    "StoryEvent",
    "default_corpus_path",
    "default_plot_graph_path",
    "generate_corpus",
    "load_corpus",
    "load_plot_graph",
    "write_corpus",
]
