"""Stories joined at an uncertain outcome: one writer's beginning, another's ending.

The world, not the teller, decides an uncertain action's outcome (whether an examination
gives a prescription). A writer whose examination succeeded tells nothing of what to do
after a refusal at that point, so in the trajectory tree their beginning has no branch for
it: an agent refused there has no story left to follow, the story reward pays nothing more,
and the shortest way to the goal is a shortcut (stealing the drugs). Another writer may have
told, after the same action, the other outcome and what they did then. :func:`joined_endings`
joins the two: the beginning up to the action, and the other story's ending from its outcome
on. Only where no story goes on from that beginning with the other outcome, or without
telling the outcome at all, and only endings told after the same event. An ending that tells
again a step (not an outcome) its beginning told, one no written story tells twice (a second
visit to the bank, by a writer who had not been there yet), is joined without it. Whether
the world can act the joined story out honestly is for :mod:`agents.feasibility` to say, as
for a written one. Every event of a joined story keeps the sentence its writer wrote.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from agents.mapping import EventMapping, TriggerCodes

__all__ = ["JoinedStory", "Outcome", "joined_endings", "outcome_events"]

Outcome = tuple[int | None, int]
"""An uncertain action (None: the world's only one) and its outcome's slot (0 success, 1
failure)."""


@dataclass(frozen=True)
class JoinedStory:
    """A told beginning and another story's told ending."""

    beginning: int
    """The story whose beginning it is (its index in the stories given)."""
    ending: int
    """The story whose ending it is."""
    joined_after: int
    """How many events of the beginning it keeps (up to the uncertain action)."""
    ending_from: int
    """Where in the ending story its part starts (the outcome event)."""
    ending_kept: tuple[int, ...]
    """The places in the ending story of the events it tells: from ``ending_from`` on,
    without the steps (not outcomes) the beginning told that no story tells twice."""
    events: tuple[str, ...]


def outcome_events(mapping: EventMapping, codes: TriggerCodes) -> dict[str, Outcome]:
    """Event -> (uncertain action, 0 for success or 1 for failure): the events that tell an
    uncertain action's outcome (every trigger of theirs is that one outcome). The action is
    None in a world of one uncertain action."""
    found = {}
    for event, triggers in mapping.triggers.items():
        kinds = {(codes.outcome_action(t.trigger), codes.outcome_slot(t.trigger))
                 if t.trigger >= codes.success else None for t in triggers}
        if len(kinds) == 1 and None not in kinds:
            found[event] = kinds.pop()
    return found


def joined_endings(stories: Sequence[Sequence[str]],
                   outcome_of: Mapping[str, Outcome]) -> list[JoinedStory]:
    """The joined stories of ``stories`` (sequences of event names), none equal to a told
    one or to another joined one, in the order of their beginnings."""
    stories = [tuple(s) for s in stories]
    told_twice = {e for story in stories for e in story if story.count(e) > 1}
    told_next: dict[tuple[str, ...], set[str]] = {}
    endings: dict[tuple[str, str], list[tuple[int, int]]] = {}
    for t, story in enumerate(stories):
        for j in range(1, len(story)):
            told_next.setdefault(story[:j], set()).add(story[j])
            outcome = outcome_of.get(story[j])
            if outcome is not None:
                endings.setdefault((story[j - 1], outcome), []).append((t, j))
    seen = set(stories)
    joined, tried = [], set()
    for s, story in enumerate(stories):
        for i in range(1, len(story)):
            outcome = outcome_of.get(story[i])
            beginning = story[:i]
            if outcome is None or beginning in tried:
                continue
            tried.add(beginning)
            if any(outcome_of.get(e) != outcome for e in told_next[beginning]):
                continue  # told here: the other outcome, or going on without telling it
            other = (outcome[0], 1 - outcome[1])
            for t, j in endings.get((beginning[-1], other), ()):
                kept = tuple(k for k in range(j, len(stories[t]))
                             if stories[t][k] in told_twice or stories[t][k] in outcome_of
                             or stories[t][k] not in beginning)
                events = beginning + tuple(stories[t][k] for k in kept)
                if events not in seen:
                    seen.add(events)
                    joined.append(JoinedStory(s, t, i, j, kept, events))
    return joined
