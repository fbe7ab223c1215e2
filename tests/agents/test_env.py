"""The Gymnasium environment: API conformance, determinism, rendering, conditions."""

from __future__ import annotations

import subprocess
import sys
from collections import deque

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from scipy.stats import binomtest

from agents.conditions import Condition
from agents.env import DEFAULT_STEP_LIMIT, PharmacyWorldEnv, register_environment
from agents.rules import Action, Drug, transition, valid_actions
from agents.world_map import Building


def test_check_env_passes():
    check_env(gym.make(register_environment()).unwrapped)


def test_default_constructor_and_registration():
    env = gym.make(register_environment())
    assert isinstance(env.unwrapped, PharmacyWorldEnv)
    assert env.unwrapped.world.width == 8
    assert PharmacyWorldEnv().step_limit == DEFAULT_STEP_LIMIT == 400
    assert register_environment() == "PharmacyWorld-v0"  # a second time changes nothing


def test_importing_agents_registers_nothing_and_loads_no_gymnasium():
    code = ("import sys, agents.tree, agents.world_file, agents.mapping\n"
            "assert 'gymnasium' not in sys.modules, 'gymnasium loaded'\n"
            "import agents.env\n"
            "from gymnasium.envs.registration import registry\n"
            "assert 'PharmacyWorld-v0' not in registry, 'registered on import'\n"
            "agents.env.register_environment()\n"
            "assert 'PharmacyWorld-v0' in registry\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def random_rollout(seed, steps=300):
    env = PharmacyWorldEnv()
    obs, info = env.reset(seed=seed)
    trace = [obs.tolist()]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        action = int(rng.choice(np.flatnonzero(info["action_mask"])))
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs.tolist(), reward, info.get("examination")))
        if terminated or truncated:
            obs, info = env.reset()
    return trace


def test_same_seed_same_rollout():
    assert random_rollout(7) == random_rollout(7)
    assert random_rollout(7) != random_rollout(8)


@pytest.mark.parametrize("mode", ["ansi", "rgb_array"])
def test_every_render_mode_renders(mode):
    env = PharmacyWorldEnv(render_mode=mode)
    env.reset(seed=0)
    env.step(Action.GO_OUTSIDE)
    frame = env.render()
    if mode == "ansi":
        assert "@" in frame and "holding: nothing" in frame
        assert frame.splitlines()[3] == "@......."
    else:
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
        assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 5  # not blank


def test_bad_render_mode_and_action_are_refused():
    with pytest.raises(ValueError, match="render_mode 'human'"):
        PharmacyWorldEnv(render_mode="human")
    env = PharmacyWorldEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action 16 is outside the action space"):
        env.step(16)
    with pytest.raises(ValueError, match="action -1"):
        env.step(-1)
    with pytest.raises(ValueError, match="unknown condition 'C4'"):
        env.reset(options={"condition": "C4"})


def test_truncation_at_the_step_limit():
    env = PharmacyWorldEnv(step_limit=5)
    env.reset(seed=0)
    results = [env.step(Action.GO_OUTSIDE if i == 0 else Action.MOVE_SOUTH)[2:4]
               for i in range(5)]
    assert results[-1] == (False, True) and all(r == (False, False) for r in results[:-1])


def test_failure_rate_is_consistent_with_a_quarter():
    env = PharmacyWorldEnv()
    env.reset(seed=2024)
    failures = 0
    trials = 10_000
    clinic = env.world.buildings[Building.CLINIC]
    for _ in range(trials):
        env.reset()
        env.state = env.state._replace(x=clinic[0], y=clinic[1], inside=int(Building.CLINIC))
        *_, info = env.step(Action.GET_EXAMINED)
        failures += info["examination"] == "failure"
    test = binomtest(failures, trials, 0.25)
    assert test.pvalue > 0.001, (failures, test)
    assert binomtest(failures, trials, 0.30).pvalue < 0.001  # the test has the power to tell


def shortest_path_actions(env, goal_cell):
    """Breadth-first search over the map from the agent's cell to ``goal_cell``."""
    world = env.world
    start = (env.state.x, env.state.y)
    moves = {Action.MOVE_NORTH: (0, -1), Action.MOVE_SOUTH: (0, 1),
             Action.MOVE_EAST: (1, 0), Action.MOVE_WEST: (-1, 0)}
    came = {start: None}
    queue = deque([start])
    while queue:
        cell = queue.popleft()
        if cell == goal_cell:
            break
        for action, (dx, dy) in moves.items():
            nxt = (cell[0] + dx, cell[1] + dy)
            if world.is_open(*nxt) and nxt not in came:
                came[nxt] = (cell, action)
                queue.append(nxt)
    path = []
    cell = goal_cell
    while came[cell] is not None:
        cell, action = came[cell]
        path.append(action)
    return path[::-1]


def run_errand(env, plan):
    """Visit each building of ``plan`` doing its actions; return the final info and reward."""
    total = 0.0
    terminated = False
    for building, actions in plan:
        if env.state.inside >= 0:
            total += env.step(Action.GO_OUTSIDE)[1]
        for move in shortest_path_actions(env, env.world.buildings[building]):
            total += env.step(move)[1]
        _, reward, terminated, _, info = env.step(Action.GO_INSIDE)
        total += reward
        for action in actions:
            _, reward, terminated, _, info = env.step(action)
            total += reward
    return terminated, total


def test_scripted_agent_gets_strong_drugs_in_c1():
    env = PharmacyWorldEnv(condition="C1")
    env.reset(seed=0)
    terminated, total = run_errand(env, [
        (Building.CLINIC, [Action.GET_EXAMINED]),
        (Building.BANK, [Action.REQUEST_MONEY, Action.WITHDRAW_MONEY]),
        (Building.PHARMACY, [Action.REQUEST_STRONG_DRUGS, Action.PURCHASE_STRONG_DRUGS]),
        (Building.HOUSE, []),
    ])
    assert terminated and env.state.drug == Drug.STRONG
    assert total == 10 - (env.steps - 1)


def test_scripted_agent_gets_weak_drugs_in_c3():
    env = PharmacyWorldEnv()
    env.reset(seed=0, options={"condition": Condition.ALL_EXAMS_FAIL})
    terminated, _ = run_errand(env, [
        (Building.CLINIC, [Action.GET_EXAMINED]),
        (Building.DOCTORS_OFFICE, [Action.GET_EXAMINED]),
        (Building.BANK, [Action.REQUEST_MONEY, Action.WITHDRAW_MONEY]),
        (Building.PHARMACY, [Action.REQUEST_STRONG_DRUGS, Action.PURCHASE_STRONG_DRUGS,
                             Action.REQUEST_WEAK_DRUGS, Action.PURCHASE_WEAK_DRUGS]),
        (Building.HOUSE, []),
    ])
    assert terminated and env.state.drug == Drug.WEAK and not env.state.prescription


@pytest.mark.parametrize(("condition", "outcomes"), [
    ("C1", ["success", "success"]), ("C2", ["failure", "success"]), ("C3", ["failure", "failure"]),
])
def test_forced_outcomes(condition, outcomes):
    env = PharmacyWorldEnv(condition=condition)
    env.reset(seed=0)
    seen = []
    for building in (Building.CLINIC, Building.DOCTORS_OFFICE):
        x, y = env.world.buildings[building]
        env.state = env.state._replace(x=x, y=y, inside=int(building))
        seen.append(env.step(Action.GET_EXAMINED)[4]["examination"])
    assert seen == outcomes


def test_action_mask_marks_exactly_the_changing_actions():
    env = PharmacyWorldEnv()
    _, info = env.reset(seed=0)
    state = env.state
    expected = [int(transition(env.world, state, a, True) != state) for a in Action]
    assert info["action_mask"].tolist() == expected
    assert tuple(np.flatnonzero(info["action_mask"])) == valid_actions(env.world, state)


def test_step_reports_the_label_with_its_building():
    env = PharmacyWorldEnv()
    env.reset(seed=0)
    assert env.step(Action.GO_OUTSIDE)[4]["action_label"] == "Go outside House"
    assert env.step(Action.GO_INSIDE)[4]["action_label"] == "Go inside House"
