"""Frames, GIF, MP4 and storyboard, drawn by agents/world_drawing.py under Agg."""

from __future__ import annotations

import json
import shutil
import subprocess

import matplotlib
import numpy as np
import pytest
from PIL import Image
from scipy import ndimage

from agents.world_drawing import BUILDING_COLOURS, WorldFigure
from agents.world_map import Building
from replays.rendering import (
    HOLD_SECONDS,
    frame_images,
    key_frame_indices,
    replay_frames,
    save_gif,
    save_mp4,
    save_storyboard,
)

AGENT_RGB = np.array([0x22, 0x22, 0x22])


def _hex_rgb(colour):
    return np.array([int(colour[i:i + 2], 16) for i in (1, 3, 5)])


def _agent_pixel(figure: WorldFigure, image, x, y):
    """The pixel at the centre of cell (x, y) in an image of ``figure``."""
    px, py = figure.axes.transData.transform((x, y))
    return image[int(round(image.shape[0] - py)), int(round(px))]


def test_backend_is_agg():
    assert matplotlib.get_backend().lower() == "agg"


def test_frames_are_start_each_step_and_end(quixote_c1_replay):
    frames = replay_frames(quixote_c1_replay, steps_per_second=4)
    steps = quixote_c1_replay["steps"]
    assert len(frames) == len(steps) + 1 == 37
    assert frames[0].caption.startswith("Start") and frames[0].seconds == HOLD_SECONDS
    assert [f.caption for f in frames[1:-1]][:3] == ["Go outside House", "Move north",
                                                     "Move north"]
    exam = next(f for f in frames if f.caption.startswith("Get examined"))
    assert exam.caption == "Get examined: a prescription is given"
    assert frames[-1].caption == "Home with strong drugs after 35 steps"
    assert all(f.seconds == 0.25 for f in frames[1:-1])
    with pytest.raises(ValueError, match="positive number, got 0"):
        replay_frames(quixote_c1_replay, steps_per_second=0)


def test_the_drawing_puts_the_agent_where_the_replay_says(quixote_c1_replay, world):
    figure = WorldFigure(world)
    frames = replay_frames(quixote_c1_replay)
    images = list(frame_images(quixote_c1_replay, frames))
    checked = 0
    for frame, image in zip(frames, images, strict=True):
        state = frame.state
        if state.inside < 0 and world.building_at(state.x, state.y) is None:
            figure.show(state)  # same geometry: locate the cell's centre in pixels
            assert np.abs(_agent_pixel(figure, image, state.x, state.y).astype(int)
                          - AGENT_RGB).max() <= 12
            checked += 1
    assert checked == 22 - 4  # four of the C1 errand's 22 moves end at a building's door
    # Nothing drawn touches the image's edges (the grid's right edge used to be clipped).
    first = images[0]
    for edge in (first[:, 0], first[:, -1], first[0], first[-1]):
        assert (edge == 255).all()


def test_gif_has_one_frame_per_step_plus_start_and_end(quixote_c1_replay, world, tmp_path):
    path = save_gif(quixote_c1_replay, tmp_path / "replay.gif", steps_per_second=2)
    steps = quixote_c1_replay["steps"]
    figure = WorldFigure(world)
    with Image.open(path) as gif:
        assert gif.n_frames == len(steps) + 1  # start, 35 actions, end
        durations = []
        for index in range(gif.n_frames):
            gif.seek(index)
            durations.append(gif.info["duration"])
            if 1 <= index < len(steps):
                record = steps[index]
                on_open_ground = record["inside"] is None and (record["x"], record["y"]) not in (
                    world.buildings)
                if on_open_ground:
                    image = np.asarray(gif.convert("RGB"))
                    assert np.abs(_agent_pixel(figure, image, record["x"], record["y"])
                                  .astype(int) - AGENT_RGB).max() <= 24
    assert durations == [1500] + [500] * 35 + [1500]


def test_storyboard_shows_the_key_frames(quixote_c1_replay, tmp_path):
    frames = replay_frames(quixote_c1_replay)
    keys = key_frame_indices(frames, quixote_c1_replay)
    non_moves = [r for r in quixote_c1_replay["steps"][1:] if not r["action"].startswith("Move")]
    assert len(keys) == 1 + len(non_moves) + 1 == 15
    path = save_storyboard(quixote_c1_replay, tmp_path / "board.png", columns=5, title="C1")
    image = np.asarray(Image.open(path).convert("RGB")).astype(int)
    # Every panel draws the House once: count the House-coloured regions.
    house = np.abs(image - _hex_rgb(BUILDING_COLOURS[Building.HOUSE])).max(axis=2) <= 6
    labels, _ = ndimage.label(house)
    sizes = np.bincount(labels.ravel())[1:]
    # The name and the agent cut a few crumbs off a panel's House; count the whole blocks.
    assert (sizes >= sizes.max() / 3).sum() == 15
    with pytest.raises(ValueError, match="columns must be a positive whole number, got 0"):
        save_storyboard(quixote_c1_replay, tmp_path / "x.png", columns=0)


@pytest.mark.skipif(shutil.which("ffmpeg") is None or shutil.which("ffprobe") is None,
                    reason="ffmpeg and ffprobe are needed for the MP4")
def test_mp4_holds_start_and_end(quixote_c1_replay, tmp_path):
    path = save_mp4(quixote_c1_replay, tmp_path / "replay.mp4", steps_per_second=2)
    probe = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
         "stream=nb_read_frames,codec_name,avg_frame_rate", "-of", "json", str(path)],
        capture_output=True, text=True, check=True)
    stream = json.loads(probe.stdout)["streams"][0]
    assert stream["codec_name"] == "h264" and stream["avg_frame_rate"] == "2/1"
    assert int(stream["nb_read_frames"]) == 35 + 2 * 3  # the start and end held 1.5 s each


def test_no_ffmpeg_means_no_mp4(quixote_c1_replay, tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert save_mp4(quixote_c1_replay, tmp_path / "replay.mp4") is None
    assert not (tmp_path / "replay.mp4").exists()


def test_shared_frames_give_the_same_gif(quixote_c1_replay, tmp_path):
    from replays.rendering import rendered_frames

    drawn = rendered_frames(quixote_c1_replay, steps_per_second=2)
    alone = save_gif(quixote_c1_replay, tmp_path / "alone.gif", steps_per_second=2)
    shared = save_gif(quixote_c1_replay, tmp_path / "shared.gif", steps_per_second=2,
                      rendered=drawn)
    assert alone.read_bytes() == shared.read_bytes()
    with pytest.raises(ValueError, match="another speed than 4"):
        save_gif(quixote_c1_replay, tmp_path / "x.gif", steps_per_second=4, rendered=drawn)
