"""The researcher's choice of actions per event, in the words of the mapping file.

A choice is a list of the project's world's action labels (``Withdraw money``, ``Go inside
Bank``) or outcomes (``examination succeeds``, ``examination fails``); an empty list maps the
event to nothing, which removes it from the tree (paper 6.1). Pharmacy World's hand-made
mapping's events and the actions whose removal the paper found to invite stealing come from
the shipped files.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path

from agents.mapping import EventMapping, Trigger, default_mapping_path
from study_server.workbench.worlds import DEFAULT_WORLD, ProjectWorld

__all__ = [
    "action_options",
    "choice_mapping",
    "handmade_labels",
    "stealing_labels",
]


def action_options(world: ProjectWorld | None = None) -> list[str]:
    """Every label an event of ``world`` (default: Pharmacy World) may map to: its actions
    (no moves), then its outcomes."""
    return list((world or ProjectWorld(DEFAULT_WORLD)).labels)


def choice_mapping(choices: Mapping[str, Iterable[str]],
                   weights: Mapping[str, Mapping[str, tuple[float, float]]] | None = None,
                   world: ProjectWorld | None = None) -> EventMapping:
    """The :class:`EventMapping` of ``world`` (default: Pharmacy World) of event -> labels
    (events with no label are left out; an unknown label is a ValueError).

    ``weights``: event -> label -> (weight, similarity) of the triggers that label stands
    for; a label without one (a researcher's choice) weighs 1."""
    world = world or ProjectWorld(DEFAULT_WORLD)
    weights = weights or {}
    triggers: dict[str, tuple[Trigger, ...]] = {}
    for event, labels in choices.items():
        found: dict[int, tuple[float, float]] = {}
        for label in labels:
            if label not in world.labels:
                raise ValueError(f"{label!r} is not an action of {world.title}; expected one "
                                 f"of {list(world.labels)!r}")
            weight = weights.get(event, {}).get(label, (1.0, 1.0))
            for t in world.labels[label]:
                found[t] = max(found.get(t, weight), weight)
        if found:
            triggers[event] = tuple(Trigger(t, w, s) for t, (w, s) in sorted(found.items()))
    return world.mapping(triggers)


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
