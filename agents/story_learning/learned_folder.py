"""The files of a folder that ``quixote stories learn`` writes: their names, without loading
the learner (``quixote train`` reads the warnings of the folder it trains on)."""

from __future__ import annotations

__all__ = ["OUTPUT_FILES", "WARNINGS_FILE"]

WARNINGS_FILE = "warnings.txt"
"""The learned folder's warnings, one a line, which ``quixote train`` repeats."""

OUTPUT_FILES = ("events.json", "plot_graph.toml", "stories.jsonl", "mapping.toml",
                "plot_graph.png", "plot_graph.svg", "report.md", WARNINGS_FILE)
"""What :func:`agents.story_learning.output_folder.write_output_folder` writes."""
