"""People play in a real browser (Debian's chromium through Playwright): three whole games
with the keyboard, one per condition, and one with the touch buttons on a phone-sized
screen; the stored plays then export as replays that re-simulate."""

from __future__ import annotations

import sqlite3

import pytest

from agents.policies import HumanPolicy
from agents.rollout import rollout
from agents.rules import Action, actions_at
from agents.scenario import Scenario
from study_server.design import load_design

pytestmark = [pytest.mark.browser, pytest.mark.slow]

KEYS = {Action.MOVE_NORTH: "ArrowUp", Action.MOVE_SOUTH: "ArrowDown",
        Action.MOVE_EAST: "ArrowRight", Action.MOVE_WEST: "ArrowLeft",
        Action.GO_INSIDE: "Enter", Action.GO_OUTSIDE: "Enter"}


@pytest.fixture(scope="module")
def scripted():
    scenario = Scenario()
    human = HumanPolicy(scenario.story_mdp)
    return {c: rollout(human, c, scenario.tree, scenario.mapping) for c in ("C1", "C2", "C3")}


@pytest.fixture
def play_server(tmp_path, server_process, kit):
    design = kit.write_design(tmp_path, study={"phases": ["play"]})
    return server_process(tmp_path / "play.sqlite3", design=design)


def key_of(step) -> str:
    """The key a player presses for a step: arrows, Enter, or the action's number."""
    if step.action in KEYS:
        return KEYS[step.action]
    here = [a for a in actions_at(_place(step.state)) if a != Action.GO_OUTSIDE]
    return str(here.index(step.action) + 1)


def _place(state):
    from agents.world_map import Building

    return None if state.inside < 0 else Building(state.inside)


def begin(browser, base, viewport, **options):
    context = browser.new_context(viewport=viewport, **options)
    page = context.new_page()
    problems = []
    page.on("pageerror", lambda error: problems.append(f"page error: {error}"))
    page.on("console", lambda m: m.type == "error" and problems.append(m.text))
    page.goto(f"{base}/")
    page.click("text=I agree to take part")
    page.click("text=Start playing")
    page.wait_for_selector('#main[data-ready="true"]')
    return context, page, problems


def condition_now(database) -> dict[str, str]:
    with sqlite3.connect(database) as connection:
        return dict(connection.execute("SELECT id, condition FROM plays").fetchall())


def stored_actions(database, play_id) -> list[str]:
    with sqlite3.connect(database) as connection:
        return [a for (a,) in connection.execute(
            "SELECT action FROM play_steps WHERE play_id = ? ORDER BY step", (play_id,))]


def step_seconds(database, play_id) -> list[float]:
    """Per step, the seconds since the step before (or the play's start), by the server."""
    from itertools import pairwise

    from study_server.storage.db import elapsed_seconds

    with sqlite3.connect(database) as connection:
        times = [connection.execute("SELECT started_at FROM plays WHERE id = ?",
                                    (play_id,)).fetchone()[0]]
        times += [t for (t,) in connection.execute(
            "SELECT stored_at FROM play_steps WHERE play_id = ? ORDER BY step", (play_id,))]
    return [elapsed_seconds(*pair) for pair in pairwise(times)]


def test_three_keyboard_games_one_per_condition(browser, play_server, scripted):
    base = f"http://127.0.0.1:{play_server.port}"
    seen = {}
    for _ in range(3):
        before = condition_now(play_server.database)
        context, page, problems = begin(browser, base, {"width": 1100, "height": 900})
        (play_id, condition), = set(condition_now(play_server.database).items()) - set(
            before.items())
        run = scripted[condition]
        for number, step in enumerate(run.steps, start=1):
            page.keyboard.press(key_of(step))
            if not (step.examination or number % 8 == 0):
                continue  # the page queues the keys pressed meanwhile and sends them in turn
            page.wait_for_selector(f'#main[data-steps="{number}"]')
            if step.examination:
                caption = page.text_content("#play-caption")
                assert ("examination succeeds" if step.examination == "success"
                        else "examination fails") in caption
        page.wait_for_selector('#main[data-ended="home"]')
        assert "the errand is done" in page.text_content("#play-caption")
        page.click("#continue")
        page.wait_for_selector("#completion-code")
        assert problems == []
        context.close()
        assert stored_actions(play_server.database, play_id) == run.actions
        # the keys were pressed at once; the page sent them at a person's pace, unrefused
        floor = load_design().phase_settings["play"].min_step_seconds
        assert min(step_seconds(play_server.database, play_id)) >= floor > 0
        seen[condition] = play_id
    assert sorted(seen) == ["C1", "C2", "C3"]  # balanced: three players, three conditions
    from study_server.phases.play.export import export_plays
    from study_server.storage.db import create_study_engine

    engine = create_study_engine(f"sqlite:///{play_server.database}")
    try:
        index = export_plays(engine, play_server.folder / "export")
    finally:
        engine.dispose()
    from replays.replay_format import load_replay

    for entry in index["plays"]:
        replay = load_replay(play_server.folder / "export" / entry["file"])
        assert replay["summary"]["acceptable"] and entry["outcome"] == "home"


def test_a_touch_game_on_a_phone_sized_screen(browser, play_server, scripted):
    base = f"http://127.0.0.1:{play_server.port}"
    context, page, problems = begin(browser, base, {"width": 360, "height": 740},
                                    has_touch=True, is_mobile=True)
    (play_id, condition), = condition_now(play_server.database).items()
    overflow = page.evaluate("document.documentElement.scrollWidth - window.innerWidth")
    assert overflow <= 0
    box = page.locator('.pad [data-action="Move north"]').bounding_box()
    assert box["height"] >= 40 and box["width"] >= 40
    run = scripted[condition]
    from agents.rules import action_label

    for number, step in enumerate(run.steps, start=1):
        if step.action in (Action.GO_INSIDE, Action.GO_OUTSIDE):
            page.tap("#enter")
        else:
            page.tap(f'button[data-action="{action_label(step.action)}"]')
        page.wait_for_selector(f'#main[data-steps="{number}"]')
        if number == len(run.steps) // 2:  # a reload mid-game resumes where it was
            page.reload()
            page.wait_for_selector(f'#main[data-ready="true"][data-steps="{number}"]')
    page.wait_for_selector('#main[data-ended="home"]')
    assert problems == []
    context.close()
    assert stored_actions(play_server.database, play_id) == run.actions
