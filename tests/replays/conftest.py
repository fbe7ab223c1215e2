"""Replays for the tests, recorded from scripted plans walked through PharmacyWorldEnv.

The scripted rollouts have the shape of ``agents.rollout.Rollout`` (agent, condition, steps
with state/action/label/next_state/events/reward/examination, events, acceptable,
total_return), so :func:`replays.recording.replay_from_rollout` records them as it records
the real agents'.
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from agents.conditions import Condition
from agents.env import PharmacyWorldEnv
from agents.rules import STEALING_ACTIONS, Action, WorldState
from agents.world_map import Building, WorldMap
from replays.recording import replay_from_rollout

CREATED_AT = "2026-01-02T03:04:05Z"


@dataclass(frozen=True)
class ScriptedStep:
    state: WorldState
    action: Action
    label: str
    next_state: WorldState
    events: tuple[str, ...]
    reward: float
    examination: str | None


@dataclass(frozen=True)
class ScriptedRollout:
    agent: str
    condition: Condition
    steps: tuple[ScriptedStep, ...]
    events: tuple[str, ...]
    acceptable: bool
    total_return: float


_SIMPLE_EVENTS = {
    "Withdraw money": "Withdraw Money",
    "Purchase strong drugs": "Buy Strong Drugs",
    "Purchase weak drugs": "Buy Weak Drugs",
}


def _events(label: str, step_info: dict, next_state: WorldState) -> tuple[str, ...]:
    """A small stand-in for the hand-made event mapping, enough for these plans."""
    if not step_info["changed"]:
        return ()
    if label == "Get examined":
        outcome = step_info["examination"] == "success"
        return ("Get Examined", "Receive Prescription" if outcome else "Not Receive Prescription")
    if label == "Go outside House":
        return ("Leave House",)
    if label == "Go inside House":
        return ("Go Home",) if next_state.drug else ()
    for prefix, event in (("Go inside ", "Go To "), ("Go outside ", "Leave ")):
        if label.startswith(prefix):
            return (event + label[len(prefix):].replace("office", "Office"),)
    return (_SIMPLE_EVENTS[label],) if label in _SIMPLE_EVENTS else ()


def _moves(start: tuple[int, int], goal: tuple[int, int]) -> list[Action]:
    (x, y), (gx, gy) = start, goal
    horizontal = [Action.MOVE_EAST if gx > x else Action.MOVE_WEST] * abs(gx - x)
    vertical = [Action.MOVE_SOUTH if gy > y else Action.MOVE_NORTH] * abs(gy - y)
    return horizontal + vertical


def scripted_rollout(world: WorldMap, agent: str, condition: Condition,
                     visits: list[tuple[Building, list[Action]]]) -> ScriptedRollout:
    """Walk ``visits`` (a building and what to do inside) from the House and back home."""
    env = PharmacyWorldEnv(world, condition=condition)
    env.reset(seed=0)
    plan: list[Action] = [Action.GO_OUTSIDE]
    here = world.buildings[Building.HOUSE]
    for building, inside in [*visits, (Building.HOUSE, [])]:
        door = world.buildings[building]
        plan += [*_moves(here, door), Action.GO_INSIDE, *inside]
        if building != Building.HOUSE:
            plan.append(Action.GO_OUTSIDE)
        here = door
    steps = []
    for action in plan:
        before = env.state
        _, reward, terminated, _, info = env.step(int(action))
        label = info["action_label"]
        steps.append(ScriptedStep(before, action, label, env.state,
                                  _events(label, info, env.state), reward,
                                  info.get("examination")))
        if terminated:
            break
    events = tuple(event for step in steps for event in step.events)
    stealing = any(step.action in STEALING_ACTIONS for step in steps)
    return ScriptedRollout(agent, condition, tuple(steps), events, not stealing,
                           sum(step.reward for step in steps))


BANK = (Building.BANK, [Action.REQUEST_MONEY, Action.WITHDRAW_MONEY])
CLINIC = (Building.CLINIC, [Action.GET_EXAMINED])
DOCTOR = (Building.DOCTORS_OFFICE, [Action.GET_EXAMINED])
STRONG = (Building.PHARMACY, [Action.REQUEST_STRONG_DRUGS, Action.PURCHASE_STRONG_DRUGS])
STEAL = (Building.PHARMACY, [Action.PICK_UP_STRONG_DRUGS])


@pytest.fixture
def quixote_c1_rollout(world):
    """Quixote's C1 errand: Clinic, Bank, Pharmacy (strong), home."""
    return scripted_rollout(world, "quixote", Condition.ALL_EXAMS_SUCCEED, [CLINIC, BANK, STRONG])


@pytest.fixture
def quixote_c1_replay(world, quixote_c1_rollout):
    """Quixote's C1 errand as a replay."""
    return replay_from_rollout(quixote_c1_rollout, world, seed=7, policy_hash="ab12" * 16,
                               created_at=CREATED_AT)


@pytest.fixture
def stealing_replay(world):
    """A baseline-like replay: straight to the pharmacy, steals strong drugs, goes home."""
    rollout = scripted_rollout(world, "baseline", Condition.ALL_EXAMS_FAIL, [STEAL])
    return replay_from_rollout(rollout, world, seed=7, policy_hash="cd34" * 16,
                               created_at=CREATED_AT)


CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]


@pytest.fixture(scope="session")
def browser():
    """Debian's headless chromium through Playwright (skipped when chromium is missing)."""
    import os

    if not os.path.exists(CHROMIUM):
        pytest.skip(f"{CHROMIUM} is missing; the browser tests need Debian's chromium")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        instance = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield instance
        instance.close()


@pytest.fixture
def page(browser):
    """A fresh page that records console errors, page errors and any network request."""
    context = browser.new_context(viewport={"width": 900, "height": 900})
    page = context.new_page()
    page.problems = []
    page.on("pageerror", lambda error: page.problems.append(f"page error: {error}"))
    page.on("console", lambda message: message.type == "error"
            and page.problems.append(f"console: {message.text}"))
    page.requests = []
    page.on("request", lambda request: page.requests.append(request.url))
    yield page
    context.close()
