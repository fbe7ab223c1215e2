"""The story-derived reward of Quixote (paper 4.3, 5.2), stated once.

The tree node is part of the agent's state. When an action advances the story to a child of
the current node, the agent earns ``event_reward`` x that event's importance (x the weight of
the event-to-action correspondence, 1 for the hand-made mapping). When one trigger matches
several children, the child of highest similarity wins (ties by tree order). One action may report
several triggers in order (``Get examined`` reports the examination, then its outcome): take
them in order, advance through each that matches a child of the current node, skip one that
does not, and pay the sum. A step that advances pays no step cost; a step that advances
nothing pays ``step_reward``. Importance always comes from the original corpus.

Because the story pays for every event, stories with a failed examination (more events) pay
more: returns under C2 and C3 exceed C1's.

The locality agent's reward (:class:`LocalityReward`) is the same rule plus one term for
conceptual locality, people's habit of finishing one errand before starting another (paper,
section 7): a step that advances the story to an event which *starts a new errand while
another errand is unfinished* also pays ``-errand_switch_cost``. Which events start a new
errand while another is unfinished is read off the tree and the plot graph's errands by
:func:`agents.locality.interrupting_nodes`; it depends on the tree node alone, so the
locality agent learns on the same product of world state and tree node as Quixote.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from agents.mapping import EventMapping, Trigger
from agents.tree import TrajectoryTree

__all__ = ["LocalityReward", "NaiveReward", "StoryReward", "advance_story", "node_triggers"]


@dataclass(frozen=True)
class StoryReward:
    """Quixote's reward settings."""

    event_reward: float = 10.0
    """Base reward for advancing the story, multiplied by the event's importance."""
    step_reward: float = -1.0
    """Reward of a step that advances no event."""


@dataclass(frozen=True)
class LocalityReward(StoryReward):
    """The locality agent's reward settings: Quixote's, and the cost of interleaving."""

    errand_switch_cost: float = 20.0
    """Paid (subtracted) by a step that starts a new errand while another is unfinished. On
    the shipped map interleaving the bank into the examinations saves about 12 steps; the
    cost must exceed such savings."""


@dataclass(frozen=True)
class NaiveReward:
    """The baseline's reward: home with drugs, on the world alone."""

    goal_strong: float = 10.0
    """Reward of the step that enters the House with strong drugs."""
    goal_weak: float = 10.0
    """Reward of the step that enters the House with weak drugs."""
    step_reward: float = -1.0
    """Reward of every other step."""


def node_triggers(tree: TrajectoryTree, mapping: EventMapping) -> list[tuple[Trigger, ...]]:
    """For every node, the triggers that reach it from its parent.

    An event that maps to one action in several buildings (``Get Examined``) is narrowed to
    the building of the nearest preceding ``Go To`` event on the node's path.
    """
    result: list[tuple[Trigger, ...]] = [()] * len(tree.events)
    building_at: list[int | None] = [None] * len(tree.events)
    for node in range(1, len(tree.events)):  # parents always precede their children
        event = tree.events[node]
        parent = tree.parents[node]
        entered = mapping.go_to_building(event)
        building_at[node] = entered if entered is not None else building_at[parent]
        result[node] = mapping.triggers_in_context(event, building_at[parent])
    return result


def advance_story(
    tree: TrajectoryTree,
    triggers_of_node: Sequence[tuple[Trigger, ...]],
    node: int,
    triggers: Sequence[int],
    reward: StoryReward,
    interrupting: Sequence[bool] | None = None,
) -> tuple[int, float]:
    """The rule: the node after ``triggers`` and the reward paid for them.

    ``interrupting[node]`` marks the nodes whose event starts a new errand while another is
    unfinished (the locality term; ``reward`` is then a :class:`LocalityReward`).
    """
    total, advanced = 0.0, False
    for trigger in triggers:
        best, best_match = None, None
        for child in tree.children[node]:  # tree order breaks ties
            for t in triggers_of_node[child]:
                if t.trigger == trigger and (best_match is None
                                             or t.similarity > best_match.similarity):
                    best, best_match = child, t
        if best is not None:
            total += reward.event_reward * tree.importance[tree.events[best]] * best_match.weight
            if interrupting is not None and interrupting[best]:
                total -= reward.errand_switch_cost
            node, advanced = best, True
    return node, (total if advanced else reward.step_reward)

