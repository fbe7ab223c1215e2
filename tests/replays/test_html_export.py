"""The self-contained HTML player in real headless Chromium, opened from ``file://``."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from PIL import Image

from agents.world_drawing import BUILDING_COLOURS
from replays import participant_view, player_script
from replays.html_export import export_html, replay_html


def _inline_scripts(page_text):
    return re.findall(r"<script>\n(.*?)\n</script>", page_text, flags=re.S)


def test_the_page_inlines_the_one_player_and_the_participant_view(quixote_c1_replay):
    text = replay_html(quixote_c1_replay)
    assert player_script() in _inline_scripts(text)
    data = re.search(r'<script type="application/json" id="replay-data">(.*?)</script>',
                     text, flags=re.S).group(1)
    import json

    assert json.loads(data) == participant_view(quixote_c1_replay)
    assert not re.search(r"(src|href)=\"(https?:)?//", text)  # nothing to fetch
    blind = replay_html(quixote_c1_replay, blind=True)
    assert "quixote agent" in text and "quixote agent" not in blind and "C1" not in blind
    with pytest.raises(ValueError, match="speed must be a positive number.*got -2"):
        replay_html(quixote_c1_replay, speed=-2)


@pytest.mark.browser
def test_plays_to_the_end_from_file_with_no_network(page, quixote_c1_replay, tmp_path):
    path = export_html(quixote_c1_replay, tmp_path / "quixote-C1.html")
    page.context.set_offline(True)
    page.goto(path.as_uri())
    stage = page.locator("#player")
    assert stage.get_attribute("data-state") == "paused"
    page.evaluate("document.addEventListener('replay-ended', () => { window.ended = true; })")
    page.select_option("select[data-control=speed]", "8")
    page.click("button[data-control=toggle]")
    assert stage.get_attribute("data-state") == "playing"
    assert page.text_content("button[data-control=toggle]") == "Pause"
    page.wait_for_selector("#player[data-state=ended]", timeout=15_000)
    assert page.evaluate("window.ended") is True
    assert page.text_content("button[data-control=toggle]") == "Play again"
    assert stage.get_attribute("data-step") == str(len(quixote_c1_replay["steps"]) - 1)
    assert page.text_content("text.replay-inventory") == "Carrying: prescription, strong drugs"
    assert page.requests == [path.as_uri()]
    assert page.problems == []

    shot = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)
    assert len(np.unique(shot.reshape(-1, 3), axis=0)) > 50  # not blank
    for colour in BUILDING_COLOURS.values():
        rgb = np.array([int(colour[i:i + 2], 16) for i in (1, 3, 5)])
        assert (np.abs(shot - rgb).max(axis=2) <= 2).sum() > 500, colour

    # Click and read back in the same task, before any timer can fire.
    clicked = page.evaluate("""() => {
        const stage = document.getElementById("player");
        document.querySelector("button[data-control=restart]").click();
        const restarted = [stage.dataset.step, stage.dataset.state];
        document.querySelector("button[data-control=toggle]").click();
        return [...restarted, stage.dataset.state];
    }""")
    assert clicked == ["0", "playing", "paused"]
