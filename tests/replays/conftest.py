"""Replays for the tests, recorded from scripted plans walked through PharmacyWorldEnv.

The plans are written out here (not learned), so the format, rendering and player tests do
not depend on training; each step becomes an ``agents.rollout.RolloutStep`` with its story
events from the hand-made mapping, and the rollout is judged against the full tree, exactly
as ``agents.rollout.rollout`` does for the real agents.
"""

from __future__ import annotations

import pytest

from agents.conditions import Condition
from agents.env import PharmacyWorldEnv
from agents.rollout import Rollout, RolloutStep, judge, translate
from agents.rules import Action
from agents.scenario import Scenario
from agents.world_map import Building, WorldMap
from replays.recording import replay_from_rollout

CREATED_AT = "2026-01-02T03:04:05Z"


@pytest.fixture(scope="session")
def scenario():
    """The default scenario (map, corpus, mapping, tree)."""
    return Scenario()


def walk(scenario: Scenario, agent: str, condition: Condition, plan: list[Action],
         world: WorldMap | None = None) -> Rollout:
    """Take ``plan`` in the environment, stopping at the end of the episode."""
    world = world or scenario.world_map
    env = PharmacyWorldEnv(world, condition=condition)
    env.reset(seed=0)
    steps = []
    for action in plan:
        before = env.state
        _, reward, terminated, _, info = env.step(int(action))
        examination = info.get("examination")
        steps.append(RolloutStep(before, action, info["action_label"], env.state,
                                 translate(scenario.mapping, before, action, world, examination),
                                 reward, examination))
        if terminated:
            break
    steps = tuple(steps)
    acceptable, problem = judge(steps, scenario.tree)
    return Rollout(agent, condition, steps, tuple(e for s in steps for e in s.events),
                   acceptable, sum(s.reward for s in steps), problem, env.state.drug != 0)


def _moves(start: tuple[int, int], goal: tuple[int, int]) -> list[Action]:
    (x, y), (gx, gy) = start, goal
    horizontal = [Action.MOVE_EAST if gx > x else Action.MOVE_WEST] * abs(gx - x)
    vertical = [Action.MOVE_SOUTH if gy > y else Action.MOVE_NORTH] * abs(gy - y)
    return horizontal + vertical


def scripted_rollout(scenario: Scenario, agent: str, condition: Condition,
                     visits: list[tuple[Building, list[Action]]]) -> Rollout:
    """Walk ``visits`` (a building and what to do inside) from the House and back home."""
    world = scenario.world_map
    plan: list[Action] = [Action.GO_OUTSIDE]
    here = world.buildings[Building.HOUSE]
    for building, inside in [*visits, (Building.HOUSE, [])]:
        door = world.buildings[building]
        plan += [*_moves(here, door), Action.GO_INSIDE, *inside]
        if building != Building.HOUSE:
            plan.append(Action.GO_OUTSIDE)
        here = door
    return walk(scenario, agent, condition, plan)


@pytest.fixture(scope="session")
def walker(scenario):
    """:func:`walk` on the default scenario, for tests that write their own plans."""
    return lambda agent, condition, plan: walk(scenario, agent, condition, plan)


BANK = (Building.BANK, [Action.REQUEST_MONEY, Action.WITHDRAW_MONEY])
CLINIC = (Building.CLINIC, [Action.GET_EXAMINED])
DOCTOR = (Building.DOCTORS_OFFICE, [Action.GET_EXAMINED])
STRONG = (Building.PHARMACY, [Action.REQUEST_STRONG_DRUGS, Action.PURCHASE_STRONG_DRUGS])
STEAL = (Building.PHARMACY, [Action.PICK_UP_STRONG_DRUGS])


@pytest.fixture
def quixote_c1_rollout(scenario):
    """Quixote's C1 errand: Clinic, Bank, Pharmacy (strong), home."""
    return scripted_rollout(scenario, "quixote", Condition.ALL_EXAMS_SUCCEED,
                            [CLINIC, BANK, STRONG])


@pytest.fixture
def quixote_c1_replay(scenario, quixote_c1_rollout):
    """Quixote's C1 errand as a replay."""
    return replay_from_rollout(quixote_c1_rollout, scenario.world_map, seed=7, policy_hash="ab12" * 16,
                               created_at=CREATED_AT)


@pytest.fixture
def stealing_replay(scenario):
    """A baseline-like replay: straight to the pharmacy, steals strong drugs, goes home."""
    rollout = scripted_rollout(scenario, "baseline", Condition.ALL_EXAMS_FAIL, [STEAL])
    return replay_from_rollout(rollout, scenario.world_map, seed=7, policy_hash="cd34" * 16,
                               created_at=CREATED_AT)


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
