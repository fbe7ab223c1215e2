"""The researcher's edits of learned events, applied to an :class:`EventClustering`.

Each edit is a small JSON object (``{"op": "rename", "event": ..., "name": ...}``); events are
named by their current name. An edit that does not fit the events it is applied to raises
:class:`EditError` naming what is missing, and changes nothing.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from agents.story_learning.events import DiscardedSentence, EventClustering, LearnedEvent

__all__ = ["DISCARDED_BY_RESEARCHER", "EVENT_OPS", "EditError", "apply_event_edit",
           "edit_touches"]

EVENT_OPS = ("rename", "merge", "split", "move", "discard")
"""The edits of events."""
DISCARDED_BY_RESEARCHER = "discarded by the researcher"


class EditError(ValueError):
    """An edit that cannot be applied to the current events (nothing was changed)."""


def _name(value: Any, what: str) -> str:
    if not isinstance(value, str) or not value.strip() or len(value.strip()) > 80:
        raise EditError(f"{what} {value!r} is not valid; expected a name of 1-80 characters")
    return value.strip()


def _find(clustering: EventClustering, name: Any) -> LearnedEvent:
    for event in clustering.events:
        if event.name == name:
            return event
    raise EditError(f"event {name!r} does not exist (any more); expected one of "
                    f"{sorted(e.name for e in clustering.events)!r}")


def _fresh(clustering: EventClustering, name: str, allowed: tuple[str, ...] = ()) -> str:
    if name not in allowed and any(e.name == name for e in clustering.events):
        raise EditError(f"an event named {name!r} exists already; expected a new name")
    return name


def _ordered(clustering: EventClustering, sentences) -> tuple:
    order = {s.id: i for i, s in enumerate(clustering.corpus.sentences())}
    return tuple(sorted(sentences, key=lambda s: order[s.id]))


def _replace(clustering: EventClustering, events: list[LearnedEvent],
             discarded: tuple[DiscardedSentence, ...] | None = None) -> EventClustering:
    return EventClustering(clustering.corpus, tuple(events),
                           clustering.discarded if discarded is None else discarded)


def edit_touches(edit: Mapping[str, Any], clustering: EventClustering | None = None
                 ) -> list[str]:
    """What an edit changes, as ``event:<name>`` keys (for telling concurrent edits apart)."""
    op = edit.get("op")
    names: list[str] = []
    if op in ("rename", "split", "discard"):
        names = [edit.get("event"), edit.get("name")]
    elif op == "merge":
        names = [*edit.get("events", []), edit.get("name")]
    elif op == "move":
        names = [edit.get("to")]
        if clustering is not None:
            names.append(clustering.event_of().get(edit.get("sentence")))
    return sorted({f"event:{n}" for n in names if isinstance(n, str)})


def apply_event_edit(clustering: EventClustering, edit: Mapping[str, Any]) -> EventClustering:
    """The events after ``edit``; :class:`EditError` when it does not apply."""
    op = edit.get("op")
    events = list(clustering.events)
    if op == "rename":
        old = _find(clustering, edit.get("event"))
        name = _fresh(clustering, _name(edit.get("name"), "new name"))
        return _replace(clustering, [LearnedEvent(name, e.sentences) if e is old else e
                                     for e in events])
    if op == "merge":
        chosen = edit.get("events")
        if not isinstance(chosen, list) or len(chosen) != 2 or chosen[0] == chosen[1]:
            raise EditError(f"merge events {chosen!r} is not valid; expected two different "
                            "event names")
        first, second = _find(clustering, chosen[0]), _find(clustering, chosen[1])
        name = _fresh(clustering, _name(edit.get("name") or first.name, "merged name"),
                      (first.name, second.name))
        merged = LearnedEvent(name, _ordered(clustering, first.sentences + second.sentences))
        out = []
        for e in events:
            if e is first:
                out.append(merged)
            elif e is not second:
                out.append(e)
        return _replace(clustering, out)
    if op == "split":
        event = _find(clustering, edit.get("event"))
        ids = edit.get("sentences")
        own = {s.id for s in event.sentences}
        if not isinstance(ids, list) or not ids or not set(ids) <= own or set(ids) == own:
            raise EditError(f"split sentences {ids!r} are not valid; expected some, not all, "
                            f"of the sentences of {event.name!r}")
        name = _fresh(clustering, _name(edit.get("name"), "new event's name"))
        keep = tuple(s for s in event.sentences if s.id not in ids)
        away = tuple(s for s in event.sentences if s.id in ids)
        out = []
        for e in events:
            out.append(LearnedEvent(e.name, keep) if e is event else e)
            if e is event:
                out.append(LearnedEvent(name, away))
        return _replace(clustering, out)
    if op == "move":
        sentence_id = edit.get("sentence")
        target = _find(clustering, edit.get("to"))
        source = clustering.event_of().get(sentence_id)
        discarded = {d.sentence.id: d for d in clustering.discarded}
        if source is None and sentence_id not in discarded:
            raise EditError(f"sentence {sentence_id!r} does not exist; expected the id of a "
                            "sentence of the corpus")
        if source == target.name:
            raise EditError(f"sentence {sentence_id!r} is in {target.name!r} already")
        if source is not None and len(_find(clustering, source).sentences) == 1:
            raise EditError(f"sentence {sentence_id!r} is the last of {source!r}; discard or "
                            "merge that event instead")
        sentence = (discarded[sentence_id].sentence if source is None else
                    next(s for s in _find(clustering, source).sentences if s.id == sentence_id))
        out = []
        for e in events:
            if e.name == source:
                e = LearnedEvent(e.name, tuple(s for s in e.sentences if s.id != sentence_id))
            if e is target:
                e = LearnedEvent(e.name, _ordered(clustering, (*e.sentences, sentence)))
            out.append(e)
        kept = tuple(d for d in clustering.discarded if d.sentence.id != sentence_id)
        return _replace(clustering, out, kept)
    if op == "discard":
        event = _find(clustering, edit.get("event"))
        dropped = tuple(DiscardedSentence(s, f"{DISCARDED_BY_RESEARCHER} ({event.name})")
                        for s in event.sentences)
        return _replace(clustering, [e for e in events if e is not event],
                        clustering.discarded + dropped)
    raise EditError(f"event edit {op!r} is not known; expected one of {EVENT_OPS!r}")
