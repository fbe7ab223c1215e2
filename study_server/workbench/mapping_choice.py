"""The researcher's choice of actions per event, in the words of the mapping file.

A choice is a list of action labels (``Withdraw money``, ``Go inside Bank``) or outcomes
(``examination succeeds``, ``examination fails``); an empty list maps the event to nothing,
which removes it from the tree (paper 6.1). The hand-made mapping's events and the actions
whose removal the paper found to invite stealing come from the shipped files.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path

from agents.mapping import (
    OUTCOME_FAILURE,
    OUTCOME_SUCCESS,
    EventMapping,
    Trigger,
    default_mapping_path,
    parse_action_label,
)
from agents.rules import MOVE_ACTIONS, Action, action_label, actions_at
from agents.world_map import Building

__all__ = [
    "OUTCOME_LABELS",
    "action_options",
    "choice_mapping",
    "handmade_labels",
    "stealing_labels",
    "trigger_label",
]

OUTCOME_LABELS = {"examination succeeds": OUTCOME_SUCCESS,
                  "examination fails": OUTCOME_FAILURE}
"""The outcomes of ``Get examined`` an event may stand for."""


def action_options() -> list[str]:
    """Every label an event may map to: the world's actions (no moves), then the outcomes."""
    labels: list[str] = []
    for building in [None, *Building]:
        for action in actions_at(building):
            if action in MOVE_ACTIONS:
                continue
            targets = list(Building) if action == Action.GO_INSIDE else [building]
            for target in targets:
                label = action_label(action, target)
                if label not in labels:
                    labels.append(label)
    return labels + list(OUTCOME_LABELS)


def trigger_label(trigger: int) -> str:
    """The label of a trigger as a choice names it (``Withdraw money``, ``Go inside Bank``,
    ``examination fails``)."""
    for label, outcome in OUTCOME_LABELS.items():
        if trigger == outcome:
            return label
    action, place = divmod(trigger, len(Building) + 1)
    return action_label(action, None if place == 0 else Building(place - 1))


def _triggers(label: str) -> list[int]:
    if label in OUTCOME_LABELS:
        return [OUTCOME_LABELS[label]]
    return parse_action_label(label)


def choice_mapping(choices: Mapping[str, Iterable[str]],
                   weights: Mapping[str, Mapping[str, tuple[float, float]]] | None = None
                   ) -> EventMapping:
    """The :class:`EventMapping` of event -> labels (events with no label are left out).

    ``weights``: event -> label -> (weight, similarity) of the triggers that label stands
    for: the matcher's confidence and cosine for the labels it chose, as the mapping
    ``quixote stories learn`` writes; a label without one (a researcher's choice) weighs 1."""
    weights = weights or {}
    triggers: dict[str, tuple[Trigger, ...]] = {}
    for event, labels in choices.items():
        found: dict[int, tuple[float, float]] = {}
        for label in labels:
            weight = weights.get(event, {}).get(label, (1.0, 1.0))
            for t in _triggers(label):
                found[t] = max(found.get(t, weight), weight)
        if found:
            triggers[event] = tuple(Trigger(t, w, s) for t, (w, s) in sorted(found.items()))
    return EventMapping(triggers)


def handmade_labels(path: str | Path | None = None) -> dict[str, list[str]]:
    """The hand-made mapping (``agents/data/event_actions.toml``) as event -> labels."""
    path = Path(path) if path is not None else default_mapping_path()
    events = tomllib.loads(path.read_text(encoding="utf-8"))["events"]
    out = {}
    for event, spec in events.items():
        if "outcome" in spec:
            out[event] = ["examination succeeds" if spec["outcome"] == "success"
                          else "examination fails"]
        else:
            out[event] = [spec["action"]]
    return out


def stealing_labels() -> frozenset[str]:
    """The actions whose event, when missing from the tree, made the paper's agent steal."""
    # The experiments package is loaded only when a mapping is judged.
    from agents.experiments.missing import PAPER_STEALING_EVENTS

    labels = handmade_labels()
    return frozenset(label for event in PAPER_STEALING_EVENTS for label in labels[event])
