"""The output folder of ``quixote stories learn``: what was learned, as files.

:func:`write_output_folder` writes ``events.json``, ``plot_graph.toml``, ``stories.jsonl``,
``mapping.toml``, ``plot_graph.png``, ``plot_graph.svg``, ``report.md`` and ``warnings.txt``
(:data:`~agents.story_learning.learned_folder.OUTPUT_FILES`) into a temporary folder beside
it first and renames it into place, so a failure leaves nothing half-written.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

from agents.story_learning.drawing import FORMATS, draw_plot_graph_formats
from agents.story_learning.learned_folder import OUTPUT_FILES, WARNINGS_FILE
from agents.story_learning.learned_stories import LearnedStories
from agents.story_learning.report import report_markdown

__all__ = ["write_output_folder"]


def write_output_folder(learned: LearnedStories, out_dir: str | Path) -> Path:
    """Write the output folder of ``learned`` and return its path. A folder that exists is
    replaced only when it is empty or holds nothing but these outputs (an earlier run)."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    if out.is_dir():
        others = sorted(p.name for p in out.iterdir() if p.name not in OUTPUT_FILES)
        if others:
            raise ValueError(f"--out {out}: the folder holds other files ({', '.join(others[:5])}"
                             f"{', ...' if len(others) > 5 else ''}); give a new folder, or "
                             "one an earlier run wrote")
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        (staging / "events.json").write_text(
            json.dumps(learned.events_json(), indent=1, ensure_ascii=False) + "\n",
            encoding="utf-8")
        (staging / "plot_graph.toml").write_text(learned.graph.to_toml(), encoding="utf-8")
        (staging / "stories.jsonl").write_text(learned.graph.clean_corpus_jsonl(),
                                               encoding="utf-8")
        (staging / "mapping.toml").write_text(learned.proposed.to_toml(), encoding="utf-8")
        elsewhere = learned.pictures.formats if learned.pictures else ()
        here = [fmt for fmt in FORMATS if fmt not in elsewhere]
        pictures = draw_plot_graph_formats(learned.graph, here) if here else {}
        if learned.pictures:
            pictures |= learned.pictures.wait()
        for fmt, picture in pictures.items():
            (staging / f"plot_graph.{fmt}").write_bytes(picture)
        (staging / "report.md").write_text(report_markdown(learned), encoding="utf-8")
        (staging / WARNINGS_FILE).write_text("".join(f"{w}\n" for w in learned.warnings),
                                             encoding="utf-8")
        if out.exists():
            old = out.with_name(f".{out.name}-old")
            if old.exists():
                shutil.rmtree(old)
            out.rename(old)
            staging.rename(out)
            shutil.rmtree(old)
        else:
            staging.rename(out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return out
