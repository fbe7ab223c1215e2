"""A person plays Restaurant World in a real browser (Debian's chromium through Playwright):
the page draws the world the server sends (its places by name, the moves' arrows, the
actions inside the restaurant as buttons) and a dozen steps by keyboard reach the table and
the menu, every one stored as the world's own label, with no console error."""

from __future__ import annotations

import json
import sqlite3

import pytest

from agents.policies import HumanPolicy
from agents.rollout import rollout

pytestmark = pytest.mark.browser

ARROWS = {(0, -1): "ArrowUp", (0, 1): "ArrowDown", (1, 0): "ArrowRight", (-1, 0): "ArrowLeft"}


@pytest.fixture
def restaurant_server(tmp_path, server_process, restaurant_scenario):
    design = tmp_path / "design.toml"
    design.write_text(f'[study]\nphases = ["play"]\n'
                      f'world = {json.dumps(str(restaurant_scenario.world_path))}\n')
    return server_process(tmp_path / "play.sqlite3", design=design)


def key_of(world, state, action: int) -> str:
    """The key a player presses: an arrow for a move by its step, Enter at a door, else the
    action's number among those the page lists inside."""
    rule = world.rules.actions[action]
    if rule.kind == "move":
        return ARROWS[tuple(rule.step)]
    if rule.kind in ("enter", "exit"):
        return "Enter"
    listed = [a for a in world.actions_at(world.place_of(state))
              if world.rules.actions[a].kind == "act"]
    return str(listed.index(action) + 1)


def test_a_few_restaurant_world_steps_by_keyboard(browser, restaurant_server,
                                                   restaurant_scenario):
    world = restaurant_scenario.world_map
    context = browser.new_context(viewport={"width": 1100, "height": 900})
    page = context.new_page()
    problems = []
    page.on("pageerror", lambda error: problems.append(f"page error: {error}"))
    page.on("console", lambda m: m.type == "error" and problems.append(m.text))
    base = f"http://127.0.0.1:{restaurant_server.port}"
    page.goto(f"{base}/")
    page.click("text=I agree to take part")
    page.click("text=Start playing")
    page.wait_for_selector('#main[data-ready="true"]')
    assert page.text_content("#enter") == "Go outside"
    assert page.text_content("#play-caption") == "Inside the Home, carrying wallet. Off you go!"
    labels = [page.get_attribute(f'.pad [data-direction="{d}"]', "data-action")
              for d in ("north", "south", "east", "west")]
    assert labels == ["Move north", "Move south", "Move east", "Move west"]
    stage = page.text_content("#play-stage")
    assert "Restaurant" in stage and "Carrying: wallet" in stage
    with sqlite3.connect(restaurant_server.database) as connection:
        (play_id, condition), = connection.execute("SELECT id, condition FROM plays").fetchall()
    run = rollout(HumanPolicy(restaurant_scenario.story_mdp), condition,
                  restaurant_scenario.tree, restaurant_scenario.mapping)
    # out of home, down the street, into the restaurant, a table, then the menu
    steps = run.steps[:[s.label for s in run.steps].index("Read the menu") + 1]
    for number, step in enumerate(steps, start=1):
        page.keyboard.press(key_of(world, step.state, int(step.action)))
        if world.rules.actions[int(step.action)].kind == "act" or number == len(steps):
            page.wait_for_selector(f'#main[data-steps="{number}"]')
    page.wait_for_selector(f'#main[data-steps="{len(steps)}"]')
    assert page.get_attribute("#main", "data-inside") == "Restaurant"
    buttons = page.locator("#building-actions button").all_text_contents()
    assert buttons[0] == "1. Ask for a table" and "2. Wait for a table" in buttons
    assert problems == []
    context.close()
    with sqlite3.connect(restaurant_server.database) as connection:
        stored = [a for (a,) in connection.execute(
            "SELECT action FROM play_steps WHERE play_id = ? ORDER BY step", (play_id,))]
    assert stored == [s.label for s in steps]
    assert "Go inside Restaurant" in stored and stored[-1] == "Read the menu"
