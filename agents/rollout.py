"""Rollouts of a policy under a condition, translated into story events and judged.

Acceptability (SPEC section 5): every action of the rollout is translated into story events
with the hand-made mapping (moves and requests correspond to no event; an examination's
outcome gives Receive / Not Receive Prescription). The rollout is acceptable when it takes no
stealing action (a shortcut of the world file) and that event sequence is a root-to-leaf path
of the full tree.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

from agents.conditions import Condition, parse_condition
from agents.env import DEFAULT_STEP_LIMIT
from agents.mapping import EventMapping
from agents.policies import Policy
from agents.reward import StoryReward, advance_story, node_triggers
from agents.rules import as_world, pharmacy_world
from agents.tree import TrajectoryTree
from agents.world import World
from agents.world_file import is_default_world
from agents.world_tables import SUCCESS

__all__ = ["Rollout", "RolloutStep", "judge", "judge_steps", "rollout", "step_triggers",
           "told_by_rule", "translate", "walk"]


@dataclass(frozen=True)
class RolloutStep:
    """One step of a rollout."""

    state: tuple
    """The world state before the action."""
    action: int
    """The action, a member of the world's ``action_type`` (:class:`~agents.rules.Action`)."""
    label: str
    """The action's label, e.g. ``Go inside Bank``."""
    next_state: tuple
    events: tuple[str, ...]
    """The story events of this action by the hand-made mapping."""
    reward: float
    """The agent's own training reward for this step."""
    examination: str | None
    """``success`` or ``failure`` for an examination, else None."""


@dataclass(frozen=True)
class Rollout:
    """A whole rollout and its verdict."""

    agent: str
    condition: Condition
    steps: tuple[RolloutStep, ...]
    events: tuple[str, ...]
    acceptable: bool
    total_return: float
    problem: str
    """Why it is unacceptable (empty when acceptable)."""
    terminated: bool

    @property
    def actions(self) -> list[str]:
        """The action labels, in order."""
        return [s.label for s in self.steps]

    def to_dict(self) -> dict:
        """The ``quixote rollout --json`` contract."""
        return {
            "agent": self.agent,
            "condition": self.condition.label,
            "actions": self.actions,
            "events": list(self.events),
            "acceptable": self.acceptable,
            "steps": len(self.steps),
            "return": self.total_return,
            "terminated": self.terminated,
            "problem": self.problem,
        }


def step_triggers(mapping: EventMapping, state, action: int, world: World,
                  examination: str | None) -> tuple[int, ...]:
    """The triggers of ``action`` taken in ``state``: the action where it is taken, then its
    outcome, if it has one."""
    codes = mapping.codes
    triggers = [codes.action(action, as_world(world).action_place(state, action))]
    if examination is not None:
        triggers.append(codes.outcome(action, 0 if examination == "success" else 1))
    return tuple(triggers)


def translate(mapping: EventMapping, state, action: int, world: World,
              examination: str | None) -> tuple[str, ...]:
    """The story events of ``action`` taken in ``state`` (the hand-made translation)."""
    return tuple(e for t in step_triggers(mapping, state, action, world, examination)
                 for e in mapping.events_of_trigger(t))


def told_by_rule(steps: tuple[RolloutStep, ...], tree: TrajectoryTree,
                 mapping: EventMapping, world: World) -> tuple[tuple[str, ...], ...]:
    """Each step's events as the story reward reads the steps (:func:`agents.reward.advance_story`,
    the paper's rule): a step tells the child of the story so far that its trigger matches,
    if any. A learned mapping may give one action several events and leave optional events
    untold, which the hand-made translation (:func:`translate`) does not allow; judged by
    :func:`judge`, these events are a walk of ``tree`` by construction."""
    triggers = node_triggers(tree, mapping)
    reward = StoryReward()
    node, told = 0, []
    for step in steps:
        here = []
        if step.next_state == step.state:  # changed nothing: no trigger (a play's no-op)
            told.append(())
            continue
        for trigger in step_triggers(mapping, step.state, step.action, world,
                                     step.examination):
            after, _ = advance_story(tree, triggers, node, (trigger,), reward)
            if after != node:
                node = after
                here.append(tree.events[node])
        told.append(tuple(here))
    return tuple(told)


def judge_steps(steps: tuple[RolloutStep, ...], tree: TrajectoryTree, mapping: EventMapping,
                world: World, by_rule: bool | None = None
                ) -> tuple[tuple[RolloutStep, ...], bool, str]:
    """``steps`` with the events they tell, acceptable, and the first reason they are not:
    judged by :func:`judge` against ``tree``, each step's events as given (the hand-made
    translation), or with ``by_rule`` as the story reward reads them (:func:`told_by_rule`:
    a learned tree and mapping, where no hand-made corpus judges). By default the rule reads
    the steps of any world but the shipped Pharmacy World, which has a hand-made corpus."""
    if by_rule is None:
        by_rule = not is_default_world(world.rules.source)
    if by_rule:
        told = told_by_rule(steps, tree, mapping, world)
        steps = tuple(replace(step, events=here) for step, here in zip(steps, told, strict=True))
    return (steps, *judge(steps, tree, world))


def judge(steps: tuple[RolloutStep, ...], tree: TrajectoryTree,
          world: World | None = None) -> tuple[bool, str]:
    """Acceptable, or the first reason it is not (``world``'s shortcuts are refused;
    default: Pharmacy World's stealing)."""
    world = world if world is not None else pharmacy_world()
    for i, step in enumerate(steps, start=1):
        if step.action in world.shortcut_actions:
            return False, f"step {i}: {world.rules.shortcut_phrase} ({step.label})"
    events = [e for s in steps for e in s.events]
    node, depth = 0, 0
    for event in events:
        found = tree.child(node, event)
        if found is None:
            told = " > ".join(events[: depth + 1])
            return False, f"no story goes {told}"
        node, depth = found, depth + 1
    if not tree.is_leaf(node):
        return False, "the story is unfinished: " + " > ".join(events or ["(nothing)"])
    return True, ""


def walk(policy: Policy, condition: Condition | str,
         max_steps: int = DEFAULT_STEP_LIMIT) -> Iterator[tuple[int, int, int, int]]:
    """The product states a policy walks through with uncertain outcomes forced by
    ``condition``: ``(state, action, outcome slot, next state)`` per step, until a terminal
    state or ``max_steps``.

    A policy with a ``begin(condition)`` method is told the condition first (the data-driven
    human agent has one plan per condition).
    """
    condition = parse_condition(condition)
    if hasattr(policy, "begin"):
        policy.begin(condition)
    mdp = policy.mdp
    tables = mdp.world
    world = tables.world
    p = 0
    for _ in range(max_steps):
        if mdp.terminal[p]:
            return
        state = tables.states[mdp.world_state[p]]
        action = world.action_type(policy.act(p, state))
        if not mdp.mask[p, action]:
            raise ValueError(f"{policy.agent} chose {action.name}, which changes nothing in "
                             f"{state}")
        slot = SUCCESS
        if mdp.examination[p, action]:
            slot = world.forced_outcome(condition, state, action)
        p2 = int(mdp.next_state[p, action, slot])
        yield p, action, slot, p2
        p = p2


def rollout(policy: Policy, condition: Condition | str, tree: TrajectoryTree,
            mapping: EventMapping, max_steps: int = DEFAULT_STEP_LIMIT,
            by_rule: bool | None = None) -> Rollout:
    """Run ``policy`` with examinations forced by ``condition`` (:func:`walk`); judge against
    ``tree`` as :func:`judge_steps` judges (``by_rule``: whether the story reward's rule
    reads the steps, by default for any world but the shipped Pharmacy World)."""
    condition = parse_condition(condition)
    mdp = policy.mdp
    world = mdp.world
    if by_rule is None:
        by_rule = not is_default_world(world.world.rules.source)  # then no translation
    p = 0
    steps = []
    total = 0.0
    for p, action, slot, p2 in walk(policy, condition, max_steps):
        state = world.states[mdp.world_state[p]]
        examination = None
        if mdp.examination[p, action]:
            examination = "success" if slot == SUCCESS else "failure"
        steps.append(RolloutStep(
            state=state,
            action=action,
            label=world.world.action_label(action, world.world.action_place(state, action)),
            next_state=world.states[mdp.world_state[p2]],
            events=() if by_rule else translate(mapping, state, action, world.world,
                                                examination),
            reward=float(mdp.reward[p, action, slot]),
            examination=examination,
        ))
        total += float(mdp.reward[p, action, slot])
        p = p2
    steps, acceptable, problem = judge_steps(tuple(steps), tree, mapping, world.world,
                                             by_rule)
    events = tuple(e for s in steps for e in s.events)
    terminated = bool(mdp.terminal[p])
    if not terminated:
        acceptable, problem = False, (f"did not {world.world.rules.goal_phrase} in {max_steps} "
                                      f"steps")
    return Rollout(policy.agent, condition, steps, events, acceptable, total, problem,
                   terminated)
