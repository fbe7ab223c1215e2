"""Every action of Pharmacy World at every place it exists, as the text a story event is
matched by (``Withdraw money Bank``; ``Go inside Bank`` names its building already).

The word-vector matchers read them: the ambiguous-events experiment
(:mod:`agents.experiments.matching`) and the story learner's
(:mod:`agents.story_learning.action_matching`).
"""

from __future__ import annotations

from dataclasses import dataclass

from agents.mapping import action_trigger
from agents.rules import MOVE_ACTIONS, Action, action_label, actions_at
from agents.world_map import Building

__all__ = ["ActionLabel", "action_labels"]


@dataclass(frozen=True)
class ActionLabel:
    """An action at a place, and the text it is matched by."""

    trigger: int
    text: str


def action_labels() -> list[ActionLabel]:
    """Every non-move action at every place where it exists, with its matching text."""
    labels = []
    for place in [None, *Building]:
        for action in actions_at(place):
            if action in MOVE_ACTIONS:
                continue
            if action == Action.GO_INSIDE:
                labels.extend(ActionLabel(action_trigger(action, b), action_label(action, b))
                              for b in Building)
            elif action == Action.GO_OUTSIDE:
                labels.append(ActionLabel(action_trigger(action, place),
                                          action_label(action, place)))
            else:
                labels.append(ActionLabel(action_trigger(action, place),
                                          f"{action_label(action)} {place.title}"))
    return labels
