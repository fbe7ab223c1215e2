"""Training speed and convergence on this machine.

Prints: the wall time of 200,000 Quixote episodes (median of 3; building the tables and
compiling reported apart), environment steps per second, value iteration's time, peak memory;
the same number of episodes of a reference written the way a typical user would (the
Gymnasium environment stepped from a plain Python loop, a dict Q-table, the tree tracked in
Python) and the speed ratio; and over 20 seeds the share whose greedy policy is optimal along
the C1-C3 rollouts.

    python benchmarks/train.py [--seeds 20] [--reference-episodes 2000]
"""

from __future__ import annotations

import argparse
import random
import resource
import statistics
import time

import numpy as np

from agents.env import PharmacyWorldEnv
from agents.mapping import OUTCOME_FAILURE, OUTCOME_SUCCESS, action_trigger
from agents.policies import TabularPolicy
from agents.qlearning import QLearningConfig, train_q_learning
from agents.reward import advance_story, node_triggers
from agents.rollout import rollout
from agents.rules import action_place, is_examination
from agents.scenario import Scenario
from agents.solver import solve_exactly


def reference_q_learning(scenario: Scenario, config: QLearningConfig) -> int:
    """Plain-Python Q-learning on the Gymnasium environment; returns the steps taken."""
    env = PharmacyWorldEnv(scenario.world_map, failure_probability=scenario.failure_probability,
                           step_limit=config.step_limit)
    tree, triggers = scenario.tree, node_triggers(scenario.tree, scenario.mapping)
    q: dict[tuple, dict[int, float]] = {}
    rng = random.Random(config.seed)
    env.reset(seed=config.seed)
    steps = 0
    for episode in range(config.episodes):
        epsilon = config.epsilon_start + (config.epsilon_end - config.epsilon_start) * (
            episode / config.episodes)
        obs, info = env.reset()
        node = 0
        key = (tuple(obs), node)
        for _ in range(config.step_limit):
            actions = [int(a) for a in np.flatnonzero(info["action_mask"])]
            values = q.setdefault(key, {a: config.initial_q for a in actions})
            if rng.random() < epsilon:
                action = rng.choice(actions)
            else:
                action = max(actions, key=values.__getitem__)
            state = env.state
            place = action_place(env.world, state, action)
            exam = is_examination(state, action)
            obs, _, terminated, truncated, info = env.step(action)
            seq = [action_trigger(action, place)]
            if exam:
                seq.append(OUTCOME_SUCCESS if info["examination"] == "success"
                           else OUTCOME_FAILURE)
            node, reward = advance_story(tree, triggers, node, seq, scenario.story_reward)
            next_key = (tuple(obs), node)
            target = reward
            if not terminated:
                nxt = q.setdefault(next_key, {int(a): config.initial_q
                                              for a in np.flatnonzero(info["action_mask"])})
                target += config.gamma * max(nxt.values())
            values[action] += config.alpha * (target - values[action])
            steps += 1
            key = next_key
            if terminated or truncated:
                break
    return steps


def optimal_along_rollouts(scenario, q, solution) -> bool:
    """Whether every greedy action along the C1-C3 rollouts is optimal."""
    mdp = scenario.story_mdp
    policy = TabularPolicy("quixote", mdp, q, {})
    for condition in ("C1", "C2", "C3"):
        result = rollout(policy, condition, scenario.tree, scenario.mapping)
        if not result.terminated:
            return False
        p = 0
        for step in result.steps:
            if not solution.is_optimal(p, int(step.action)):
                return False
            p = mdp.next_state[p, int(step.action), 0 if step.examination != "failure" else 1]
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--reference-episodes", type=int, default=2000)
    args = parser.parse_args()

    started = time.perf_counter()
    scenario = Scenario()
    mdp = scenario.story_mdp
    built = time.perf_counter()
    train_q_learning(mdp, QLearningConfig(episodes=10))  # compile (or load the numba cache)
    warmed = time.perf_counter()
    print(f"product MDP: {mdp.n_states:,} states x {mdp.mask.shape[1]} actions "
          f"({scenario.tree.n_nodes} tree nodes, {scenario.world.n_states:,} world states)")
    print(f"building the tables: {built - started:.2f} s; compiling/loading the loop: "
          f"{warmed - built:.2f} s")

    times, steps = [], 0
    timed_q = []  # seeds 0-2 trained here are reused for the convergence count below
    for seed in range(3):
        t0 = time.perf_counter()
        q, stats = train_q_learning(mdp, QLearningConfig(seed=seed))
        times.append(time.perf_counter() - t0)
        steps = stats["environment_steps"]
        timed_q.append(q)
    median = statistics.median(times)
    print(f"200,000 Quixote episodes: median {median:.2f} s of 3 "
          f"({', '.join(f'{t:.2f}' for t in times)}); {steps:,} steps, "
          f"{steps / median / 1e6:.1f} M steps/s")

    solve_exactly(mdp)
    t0 = time.perf_counter()
    solution = solve_exactly(mdp)
    print(f"value iteration: {time.perf_counter() - t0:.3f} s ({solution.sweeps} sweeps)")

    n = args.reference_episodes
    config = QLearningConfig(episodes=n, seed=0)
    t0 = time.perf_counter()
    _, fast = train_q_learning(mdp, config)
    fast_time = time.perf_counter() - t0
    t0 = time.perf_counter()
    slow_steps = reference_q_learning(scenario, config)
    slow_time = time.perf_counter() - t0
    fast_rate = fast["environment_steps"] / fast_time
    slow_rate = slow_steps / slow_time
    print(f"{n:,} episodes: compiled {fast_time:.3f} s ({fast_rate / 1e6:.1f} M steps/s), "
          f"reference {slow_time:.1f} s ({slow_rate / 1e3:.0f} k steps/s): "
          f"{fast_rate / slow_rate:.0f} times faster per step")

    optimal = 0
    for seed in range(args.seeds):
        if seed < 3:
            q = timed_q.pop(0)  # dropped from the list as used, so memory stays as before
        else:
            q, _ = train_q_learning(mdp, QLearningConfig(seed=seed))
        optimal += optimal_along_rollouts(scenario, q, solution)
    print(f"greedy policy optimal along C1-C3: {optimal} of {args.seeds} seeds "
          f"({optimal / args.seeds:.0%})")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory (resident): {peak:.0f} MB")


if __name__ == "__main__":
    main()
