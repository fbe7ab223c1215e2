"""The compiled tables agree with ``step()`` on every reachable state and action."""

from __future__ import annotations

import numpy as np

from agents.env import PharmacyWorldEnv
from agents.rules import Action
from agents.world_tables import FAILURE, SUCCESS


def test_tables_agree_with_step_everywhere(world_tables):
    t = world_tables
    env = PharmacyWorldEnv(t.world)
    env.reset(seed=0)
    checked = 0
    naive = t.naive_reward()
    for s, state in enumerate(t.states):
        if t.terminal[s]:
            assert not t.mask[s].any()
            continue
        for action in Action:
            for outcome, condition in ((SUCCESS, "C1"), (FAILURE, "C3")):
                env.reset(options={"condition": condition})
                env.state = state
                obs, reward, terminated, _, info = env.step(int(action))
                nxt = t.next_state[s, action, outcome]
                assert t.states[nxt] == env.state, (state, action, outcome)
                assert bool(t.mask[s, action]) == info["changed"]
                assert t.terminal[nxt] == terminated
                assert naive[s, action, outcome] == reward
                checked += 1
    assert checked > 50_000


def test_examination_probabilities(world_tables):
    t = world_tables
    exams = t.examination
    assert exams.any()
    np.testing.assert_allclose(t.probability[exams], [[0.75, 0.25]] * int(exams.sum()))
    np.testing.assert_allclose(t.probability.sum(axis=2), 1.0)
    # The outcome matters exactly where the agent has no prescription yet.
    has_rx = np.array([state.prescription for state in t.states])
    s, a = np.nonzero(exams)
    differs = t.next_state[s, a, SUCCESS] != t.next_state[s, a, FAILURE]
    assert (differs == ~has_rx[s]).all()


def test_every_reachable_state_reaches_a_terminal_one(world_tables):
    t = world_tables
    reached = t.terminal.copy()
    for _ in range(200):
        grow = (t.mask & reached[t.next_state].any(axis=2)).any(axis=1) | reached
        if (grow == reached).all():
            break
        reached = grow
    assert reached.all()
