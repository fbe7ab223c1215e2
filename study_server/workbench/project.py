"""A workbench project's state, as plain JSON, and the edits that change it.

The state is everything the researcher decided: the world (the shipped world file named
when the project was created, :mod:`study_server.workbench.worlds`), the stories (text and
format), the
learning thresholds and the clustering, the edits of the learned events (replayed in order
on the clustering), and the chosen actions per event. Everything else (events, plot graph, tree, agent) is
derived from it by :mod:`study_server.workbench.learning`. :func:`apply_edit` changes the
state structurally; whether an event edit fits the events is checked on the derived events.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from typing import Any

from agents.story_learning.clustering_names import CLUSTERINGS
from study_server.workbench.event_edits import EVENT_OPS, EditError, edit_touches
from study_server.workbench.worlds import DEFAULT_WORLD, world_path

__all__ = [
    "CHOICES",
    "MAX_STORY_BYTES",
    "STORY_FORMATS",
    "THRESHOLDS",
    "apply_edit",
    "describe_edit",
    "empty_state",
    "state_json",
]

MAX_STORY_BYTES = 2 * 1024 * 1024
"""Largest story text a project accepts (an upload or a paste), in bytes of UTF-8."""
STORY_FORMATS = ("auto", "plain", "numbered", "jsonl", "clean")
"""The formats of ``quixote stories learn``, and ``clean``: a corpus whose events are known
(the project's ``stories.jsonl``)."""
THRESHOLDS: dict[str, tuple[type, float, float]] = {
    "min_event_size": (int, 1, 1000),
    "precedence_confidence": (float, 0.5, 0.9999),
    "exclusion_threshold": (float, 0.0, 1.0),
}
"""Threshold -> (type, lowest, highest); an absent threshold takes the pipeline's default."""
CHOICES: dict[str, tuple[str, ...]] = {"clustering": CLUSTERINGS}
"""Setting -> its choices, set like the thresholds (``clustering``: one cut or the
consensus, :mod:`agents.story_learning.clustering_names`); absent, the pipeline's default."""


def empty_state(world: Any = DEFAULT_WORLD) -> dict[str, Any]:
    """A new project of the shipped world file ``world`` (default: Pharmacy World): no
    stories yet. An unknown world is an :class:`EditError` naming the shipped ones."""
    try:
        world_path(world)
    except ValueError as error:
        raise EditError(str(error)) from None
    return {"world": world, "stories": None, "thresholds": {}, "edits": [], "mapping": {}}


def state_json(state: Mapping[str, Any]) -> str:
    """The state as canonical JSON (stored with each version; equal states, equal text)."""
    return json.dumps(state, sort_keys=True, ensure_ascii=False, separators=(",", ":"))


def _stories(edit: Mapping[str, Any]) -> dict[str, Any]:
    text, fmt = edit.get("text"), edit.get("format", "auto")
    if not isinstance(text, str) or not text.strip():
        raise EditError("stories text is empty; expected the stories, as a file or pasted")
    size = len(text.encode("utf-8"))
    if size > MAX_STORY_BYTES:
        raise EditError(f"stories of {size} bytes are too large; expected at most "
                        f"{MAX_STORY_BYTES} bytes")
    if fmt not in STORY_FORMATS:
        raise EditError(f"format {fmt!r} is not known; expected one of {STORY_FORMATS!r}")
    source = edit.get("source") or "<pasted text>"
    return {"text": text, "format": fmt, "source": str(source)[:200]}


def _thresholds(edit: Mapping[str, Any], current: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(current)
    values = edit.get("values")
    known = sorted({*THRESHOLDS, *CHOICES})
    if not isinstance(values, dict) or not values:
        raise EditError(f"threshold values {values!r} are not valid; expected some of "
                        f"{known!r}")
    for name, value in values.items():
        if name not in THRESHOLDS and name not in CHOICES:
            raise EditError(f"threshold {name!r} is not known; expected one of {known!r}")
        if value is None:
            out.pop(name, None)
            continue
        if name in CHOICES:
            if value not in CHOICES[name]:
                raise EditError(f"{name} = {value!r} is not valid; expected one of "
                                f"{CHOICES[name]!r}")
            out[name] = value
            continue
        kind, low, high = THRESHOLDS[name]
        ok = (isinstance(value, int | float) and not isinstance(value, bool)
              and low <= value <= high and (kind is float or float(value).is_integer()))
        if not ok:
            raise EditError(f"threshold {name} = {value!r} is not valid; expected a "
                            f"{'whole ' if kind is int else ''}number from {low:g} to {high:g}")
        out[name] = kind(value)
    return out


def _actions(edit: Mapping[str, Any]) -> list[str] | None:
    actions = edit.get("actions")
    if actions is None:
        return None
    if not isinstance(actions, list) or not all(isinstance(a, str) for a in actions):
        raise EditError(f"actions {actions!r} are not valid; expected a list of action "
                        "labels (empty: the event maps to no action), or null for the "
                        "matcher's proposal")
    return sorted(set(actions))


def apply_edit(state: Mapping[str, Any], edit: Mapping[str, Any]
               ) -> tuple[dict[str, Any], list[str]]:
    """The state after ``edit`` and what it touches (``stories``, ``threshold:<name>``,
    ``event:<name>``, ``mapping:<event>``). Event edits are only recorded here."""
    if not isinstance(edit, Mapping):
        raise EditError(f"edit {edit!r} is not valid; expected a JSON object with an 'op'")
    new = copy.deepcopy(dict(state))
    op = edit.get("op")
    if op == "stories":
        new["stories"] = _stories(edit)
        return new, ["stories"]
    if new["stories"] is None:
        raise EditError(f"edit {op!r} needs stories; upload or paste them first")
    if op == "thresholds":
        new["thresholds"] = _thresholds(edit, new["thresholds"])
        return new, sorted(f"threshold:{n}" for n in edit["values"])
    if op == "map":
        event = edit.get("event")
        if not isinstance(event, str) or not event:
            raise EditError(f"map event {event!r} is not valid; expected an event name")
        actions = _actions(edit)
        if actions is None:
            new["mapping"].pop(event, None)
        else:
            new["mapping"][event] = actions
        return new, [f"mapping:{event}"]
    if op in EVENT_OPS:
        clean = {k: edit[k] for k in ("op", "event", "events", "name", "sentences",
                                      "sentence", "to") if k in edit}
        new["edits"].append(clean)
        if op == "rename" and edit.get("event") in new["mapping"]:
            new["mapping"][str(edit.get("name")).strip()] = new["mapping"].pop(edit["event"])
        return new, edit_touches(clean)
    raise EditError(f"edit {op!r} is not known; expected one of "
                    f"{('stories', 'thresholds', 'map', *EVENT_OPS)!r}")


def describe_edit(edit: Mapping[str, Any]) -> str:
    """One line saying what an edit did, for the version list."""
    op = edit.get("op")
    if op == "stories":
        return f"stories from {edit.get('source') or '<pasted text>'} ({edit.get('format')})"
    if op == "thresholds":
        return "thresholds " + ", ".join(f"{k} = {v}" for k, v in edit["values"].items())
    if op == "map":
        actions = edit.get("actions")
        chosen = ("the matcher's proposal" if actions is None
                  else ", ".join(actions) if actions else "no action")
        return f"{edit['event']} -> {chosen}"
    if op == "rename":
        return f"rename {edit['event']!r} to {edit['name']!r}"
    if op == "merge":
        return f"merge {' and '.join(map(repr, edit['events']))}"
    if op == "split":
        return f"split {len(edit['sentences'])} sentences of {edit['event']!r} into " \
               f"{edit['name']!r}"
    if op == "move":
        return f"move sentence {edit['sentence']} to {edit['to']!r}"
    if op == "discard":
        return f"discard {edit['event']!r}"
    if op == "restore":
        return f"restore version {edit['version']}"
    return str(op)
