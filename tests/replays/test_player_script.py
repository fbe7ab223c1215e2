"""``replays/static/player.js`` in real headless Chromium, loaded the way the study server
loads it: ``<script src>`` under a Content-Security-Policy that forbids inline script."""

from __future__ import annotations

import json
import threading
from functools import partial
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer

import pytest

from agents.world_drawing import BUILDING_COLOURS
from replays import participant_view, player_script, player_script_path

pytestmark = pytest.mark.browser

CSP = "default-src 'none'; script-src 'self'; connect-src 'self'; img-src 'self'"
PAGE = """<!doctype html><html><head><meta charset="utf-8"><title>player</title>
<script src="player.js"></script><script src="boot.js" defer></script></head>
<body><div id="stage"></div></body></html>"""
BOOT = """window.replayEnded = 0;
document.addEventListener("replay-ended", function () { window.replayEnded += 1; });
window.player = ReplayPlayer.mount(document.getElementById("stage"), REPLAY,
                                    {speed: 60, captions: true});
"""


class _CspHandler(SimpleHTTPRequestHandler):
    def end_headers(self):
        self.send_header("Content-Security-Policy", CSP)
        super().end_headers()

    def do_GET(self):
        if self.path == "/favicon.ico":  # browsers ask for one; there is none
            self.send_response(204)
            self.end_headers()
            return
        super().do_GET()

    def log_message(self, format, *args):  # keep the test output clean
        pass


@pytest.fixture
def served(tmp_path, quixote_c1_replay):
    """player.js, a page and a boot script served on 127.0.0.1 with a strict CSP header."""
    (tmp_path / "player.js").write_text(player_script(), encoding="utf-8")
    (tmp_path / "index.html").write_text(PAGE, encoding="utf-8")
    view = participant_view(quixote_c1_replay)
    (tmp_path / "boot.js").write_text(f"var REPLAY = {json.dumps(view)};\n{BOOT}",
                                      encoding="utf-8")
    server = ThreadingHTTPServer(("127.0.0.1", 0),
                                 partial(_CspHandler, directory=str(tmp_path)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/index.html", view
    server.shutdown()
    server.server_close()


def test_plays_to_the_end_under_a_strict_csp(page, served):
    url, view = served
    page.goto(url)
    stage = page.locator("#stage")
    assert stage.get_attribute("data-state") == "paused"
    assert page.locator("text.replay-caption").text_content() == ""
    names = page.locator("g.replay-building").evaluate_all(
        "nodes => nodes.map(n => n.getAttribute('data-name'))")
    assert names == ["House", "Clinic", "Bank", "Doctor's office", "Pharmacy"]
    assert page.evaluate("player.play(); document.getElementById('stage').dataset.state") == (
        "playing")
    page.wait_for_selector("#stage[data-state=ended]", timeout=10_000)
    assert page.evaluate("window.replayEnded") == 1
    last = len(view["steps"]) - 1
    assert stage.get_attribute("data-step") == str(last)
    assert page.locator("text.replay-caption").text_content() == "Go inside House"
    assert page.locator("text.replay-inventory").text_content() == "Carrying: prescription, strong drugs"
    assert page.locator("text.replay-where").text_content() == "Where: inside the House"
    assert page.locator("text.replay-step").text_content() == f"Step {last} of {last}"
    assert page.problems == []


def test_pause_restart_speed_and_bad_speed(page, served):
    url, view = served
    page.goto(url)
    page.evaluate("player.setSpeed(2); player.play()")
    page.wait_for_function("() => window.player.step() >= 1", timeout=5_000)
    page.evaluate("player.pause()")
    assert page.locator("#stage").get_attribute("data-state") == "paused"
    paused_at = page.evaluate("player.step()")
    page.wait_for_timeout(700)
    assert page.evaluate("player.step()") == paused_at
    assert page.locator("text.replay-caption").text_content() == view["steps"][paused_at]["caption"]
    # Read back in the same task, before any timer can fire.
    assert page.evaluate("player.setSpeed(80); player.restart(); player.step()") == 0
    page.wait_for_selector("#stage[data-state=ended]", timeout=10_000)
    error = page.evaluate("() => { try { player.setSpeed(-1); } catch (e) { return e.message; } }")
    assert "positive number" in error and "-1" in error
    # After the end, play starts over.
    assert page.evaluate("player.play(); [player.step(), player.state()]") == [0, "playing"]
    assert page.problems == []


def test_captions_off_and_a_bad_replay(page, served):
    url, view = served
    page.goto(url)
    page.evaluate("player.destroy(); window.player = ReplayPlayer.mount("
                  "document.getElementById('stage'), REPLAY, {speed: 80, captions: false});"
                  "player.play()")
    page.wait_for_selector("#stage[data-state=ended]", timeout=10_000)
    assert page.locator("text.replay-caption").text_content() == ""
    error = page.evaluate("() => { try { ReplayPlayer.mount(document.body, {format: 'x'}); }"
                          " catch (e) { return e.name + ': ' + e.message; } }")
    assert error.startswith("TypeError") and "participant-replay" in error
    assert page.problems == []


def test_palette_matches_the_python_drawing():
    script = player_script_path().read_text(encoding="utf-8")
    for building, colour in BUILDING_COLOURS.items():
        assert f'"{building.title}": "{colour}"' in script
