"""Rendering replays with the one drawing of the world (:mod:`agents.world_drawing`).

A replay of ``T`` actions has ``T + 2`` frames: a start frame (the agent at home, held
:data:`HOLD_SECONDS`), one frame per action showing the state after it with the action's
caption (``1 / steps_per_second`` each), and an end frame (the last state with a closing
caption, held :data:`HOLD_SECONDS`). The animated GIF has exactly these frames; the MP4 has
them at ``steps_per_second`` frames a second, the start and end repeated to hold them; the
storyboard is a grid of the key frames (start, every action other than a move, end).
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.world_drawing import WorldFigure
from replays.captions import action_caption, end_caption, start_caption
from replays.resimulation import replay_states, replay_world

__all__ = [
    "DEFAULT_STEPS_PER_SECOND",
    "HOLD_SECONDS",
    "Frame",
    "RenderedFrames",
    "frame_images",
    "key_frame_indices",
    "rendered_frames",
    "replay_frames",
    "save_gif",
    "save_mp4",
    "save_storyboard",
]

DEFAULT_STEPS_PER_SECOND = 2.0
HOLD_SECONDS = 1.5
"""How long the start and end frames stay on screen."""


@dataclass(frozen=True)
class Frame:
    """One picture of a replay: the state drawn, its caption and step counter, how long shown."""

    state: tuple
    """The world state drawn."""
    caption: str
    step_text: str
    seconds: float
    step: int
    """The replay step the frame shows (the end frame shows the last step again)."""


def _check_speed(steps_per_second: float, name: str = "steps_per_second") -> float:
    """``steps_per_second`` as a float; ValueError (naming the argument ``name``) unless it is
    a positive number."""
    if not isinstance(steps_per_second, int | float) or not steps_per_second > 0:
        raise ValueError(f"{name} must be a positive number, got {steps_per_second!r}")
    return float(steps_per_second)


def replay_frames(replay: dict[str, Any],
                  steps_per_second: float = DEFAULT_STEPS_PER_SECOND) -> tuple[Frame, ...]:
    """The ``T + 2`` frames of a (validated) replay, in order."""
    seconds = 1.0 / _check_speed(steps_per_second)
    states = replay_states(replay)
    own = replay_world(replay) if "world" in replay["metadata"] else None
    records = replay["steps"]
    total = len(records) - 1
    frames = [Frame(states[0], start_caption(replay, own), f"Step 0 of {total}",
                    HOLD_SECONDS, 0)]
    frames += [Frame(states[t], action_caption(records[t], own), f"Step {t} of {total}",
                     seconds, t) for t in range(1, len(records))]
    frames.append(Frame(states[-1], end_caption(replay, own), f"Step {total} of {total}",
                        HOLD_SECONDS, total))
    return tuple(frames)


def frame_images(replay: dict[str, Any], frames: tuple[Frame, ...] | None = None
                 ) -> Iterator[np.ndarray]:
    """RGB ``uint8`` images of ``frames`` (default: all of the replay's), one figure reused."""
    frames = replay_frames(replay) if frames is None else frames
    figure = WorldFigure(replay_world(replay))
    for frame in frames:
        figure.show(frame.state, frame.caption, frame.step_text)
        yield figure.to_array()


@dataclass(frozen=True)
class RenderedFrames:
    """The frames of a replay and their RGB images, in order."""

    frames: tuple[Frame, ...]
    images: tuple[np.ndarray, ...]


def rendered_frames(replay: dict[str, Any],
                    steps_per_second: float = DEFAULT_STEPS_PER_SECOND) -> RenderedFrames:
    """Every frame of ``replay`` with its image, drawn once for several outputs to share."""
    frames = replay_frames(replay, steps_per_second)
    return RenderedFrames(frames, tuple(frame_images(replay, frames)))


def _rendered(replay: dict[str, Any], steps_per_second: float,
              rendered: RenderedFrames | None) -> RenderedFrames:
    if rendered is None:
        return rendered_frames(replay, steps_per_second)
    seconds = 1.0 / _check_speed(steps_per_second)
    if any(frame.seconds != seconds for frame in rendered.frames[1:-1]):
        raise ValueError(f"the rendered frames were timed for another speed than "
                         f"{steps_per_second!r} steps per second")
    return rendered


def save_gif(replay: dict[str, Any], path: str | Path,
             steps_per_second: float = DEFAULT_STEPS_PER_SECOND,
             rendered: RenderedFrames | None = None) -> Path:
    """Write the animated GIF (one frame per frame of :func:`replay_frames`, looping)."""
    from PIL import Image

    rendered = _rendered(replay, steps_per_second, rendered)
    frames = rendered.frames
    pictures = [Image.fromarray(image) for image in rendered.images]
    # One palette for every frame (from the first), without dithering: flat colours stay flat.
    palette = pictures[0].quantize(colors=96, method=Image.Quantize.MEDIANCUT)
    indexed = [picture.quantize(palette=palette, dither=Image.Dither.NONE)
               for picture in pictures]
    path = Path(path)
    indexed[0].save(path, save_all=True, append_images=indexed[1:], loop=0, optimize=False,
                    duration=[round(frame.seconds * 1000) for frame in frames])
    return path


def save_mp4(replay: dict[str, Any], path: str | Path,
             steps_per_second: float = DEFAULT_STEPS_PER_SECOND,
             rendered: RenderedFrames | None = None, ffmpeg: str | None = None) -> Path | None:
    """Write an H.264 MP4 through ffmpeg; return None (writing nothing) when ffmpeg is absent."""
    ffmpeg = ffmpeg or shutil.which("ffmpeg")
    if ffmpeg is None:
        return None
    rate = _check_speed(steps_per_second)
    rendered = _rendered(replay, rate, rendered)
    repeats = [max(1, round(frame.seconds * rate)) for frame in rendered.frames]
    height, width = rendered.images[0].shape[:2]
    path = Path(path)
    command = [ffmpeg, "-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo",
               "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", f"{rate:g}", "-i", "-",
               "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2:color=white", "-c:v", "libx264",
               "-pix_fmt", "yuv420p", "-movflags", "+faststart", str(path)]
    with subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE) as process:
        try:
            for image, count in zip(rendered.images, repeats, strict=True):
                process.stdin.write(image.tobytes() * count)
            process.stdin.close()
        except BrokenPipeError:
            pass
        error = process.stderr.read().decode(errors="replace")
        code = process.wait()
    if code != 0:
        raise RuntimeError(f"ffmpeg failed with exit code {code}: {error.strip()}")
    return path


def key_frame_indices(frames: tuple[Frame, ...], replay: dict[str, Any]) -> list[int]:
    """Which frames the storyboard shows: the start, every action but a move, the end."""
    records = replay["steps"]
    keep = [0]
    keep += [i for i, frame in enumerate(frames[1:-1], start=1)
             if not records[frame.step]["action"].startswith("Move ")]
    return [*keep, len(frames) - 1]


def save_storyboard(replay: dict[str, Any], path: str | Path, columns: int = 5,
                    title: str | None = None, rendered: RenderedFrames | None = None) -> Path:
    """Write a PNG of the key frames in a grid, ``columns`` wide, with an optional title."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not isinstance(columns, int) or columns < 1:
        raise ValueError(f"columns must be a positive whole number, got {columns!r}")
    if rendered is None:
        frames = replay_frames(replay)
        chosen = tuple(frames[i] for i in key_frame_indices(frames, replay))
        images = list(frame_images(replay, chosen))
    else:
        images = [rendered.images[i] for i in key_frame_indices(rendered.frames, replay)]
    rows = -(-len(images) // columns)
    height, width = images[0].shape[:2]
    panel = 2.3
    top = 0.45 if title else 0.1
    figure = Figure(figsize=(columns * panel, rows * panel * height / width + top), dpi=110)
    FigureCanvasAgg(figure)
    grid = figure.add_gridspec(rows, columns, left=0.005, right=0.995, bottom=0.005,
                               top=1 - top / figure.get_figheight(), wspace=0.03, hspace=0.03)
    for i in range(rows * columns):
        axes = figure.add_subplot(grid[i // columns, i % columns])
        axes.axis("off")
        if i < len(images):
            axes.imshow(images[i], interpolation="lanczos")
    if title:
        figure.suptitle(title, y=1 - 0.22 / figure.get_figheight(), fontsize=11, weight="bold")
    path = Path(path)
    figure.savefig(path, facecolor="white")
    return path
