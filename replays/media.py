"""Every rendered output of a replay, written beside its JSON file.

For ``<stem>.json``: ``<stem>.html`` (the self-contained player), ``<stem>.gif``,
``<stem>.mp4`` (where ffmpeg exists) and ``<stem>-storyboard.png``. Several replays can be
rendered in parallel processes (``jobs``); each process draws with its own figure.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from agents.conditions import parse_condition
from replays.html_export import export_html
from replays.rendering import rendered_frames, save_gif, save_mp4, save_storyboard

__all__ = ["MEDIA_KINDS", "parse_media_kinds", "write_media", "write_media_many"]

MEDIA_KINDS = ("html", "gif", "mp4", "storyboard")


def parse_media_kinds(text: str) -> tuple[str, ...]:
    """``"html,gif"`` -> ``("html", "gif")``; ``"all"`` and ``"none"`` as they say."""
    if text == "all":
        return MEDIA_KINDS
    if text == "none":
        return ()
    kinds = tuple(part.strip() for part in text.split(",") if part.strip())
    unknown = [kind for kind in kinds if kind not in MEDIA_KINDS]
    if unknown or not kinds:
        raise ValueError(f"unknown media kind(s) {unknown or text!r}; expected a comma-separated "
                         f"list of {', '.join(MEDIA_KINDS)}, or all, or none")
    return kinds


def _storyboard_title(replay: dict[str, Any]) -> str:
    metadata, summary = replay["metadata"], replay["summary"]
    condition = parse_condition(metadata["condition"])
    verdict = "acceptable" if summary["acceptable"] else "not acceptable"
    description = condition.description
    if "world" in metadata:
        from replays.resimulation import replay_world

        description = replay_world(replay).condition_description(condition)
    return (f"{metadata['agent'].capitalize()} agent, {condition.label} "
            f"({description}): {summary['steps']} steps, {verdict}")


def write_media(replay: dict[str, Any], directory: str | Path, stem: str,
                kinds: tuple[str, ...] = MEDIA_KINDS) -> list[Path]:
    """Write the outputs ``kinds`` of one replay; return the paths written."""
    directory = Path(directory)
    written: list[Path | None] = []
    if "html" in kinds:
        written.append(export_html(replay, directory / f"{stem}.html"))
    # The frames are drawn once and shared by the GIF, the MP4 and the storyboard.
    drawn = rendered_frames(replay) if {"gif", "mp4", "storyboard"} & set(kinds) else None
    if "gif" in kinds:
        written.append(save_gif(replay, directory / f"{stem}.gif", rendered=drawn))
    if "mp4" in kinds:
        written.append(save_mp4(replay, directory / f"{stem}.mp4", rendered=drawn))
    if "storyboard" in kinds:
        written.append(save_storyboard(replay, directory / f"{stem}-storyboard.png",
                                       title=_storyboard_title(replay), rendered=drawn))
    return [path for path in written if path is not None]


def _write_media_task(args: tuple[dict[str, Any], str, str, tuple[str, ...]]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    return write_media(*args)


def write_media_many(items: list[tuple[dict[str, Any], str]], directory: str | Path,
                     kinds: tuple[str, ...] = MEDIA_KINDS, jobs: int = 1) -> list[Path]:
    """Write the outputs of several ``(replay, stem)`` pairs, in ``jobs`` processes."""
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive whole number, got {jobs!r}")
    tasks = [(replay, str(directory), stem, kinds) for replay, stem in items]
    if jobs == 1 or len(tasks) < 2:
        return [path for task in tasks for path in write_media(*task)]
    with ProcessPoolExecutor(max_workers=min(jobs, len(tasks))) as pool:
        return [path for paths in pool.map(_write_media_task, tasks) for path in paths]
