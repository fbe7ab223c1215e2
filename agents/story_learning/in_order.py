"""A story's sentences read in order against the world's rules: where each takes the teller.

The grounding's votes (:func:`agents.story_learning.grounding.sentence_votes`) give each
sentence its cosine to every entry of the world (an action, an outcome, ``nothing``). A story
is then read in order, from where the world starts (inside the house) and with what it
starts holding, following where its votes so far took the teller and what they gained (money,
a prescription). Among the entries within the margin of a sentence's nearest, those the world
allows next win (:func:`read_in_order`).

A sentence near no step of the world can still be nearest one by a little ("So, Tomek, story
of my Friday." is nearest leaving the house), and so read it takes the teller somewhere the
story never went: "I leave house early." after it cannot leave the house again and reads as
going into it. :func:`read_story` reads such a story again with the weaker sentence read as
nothing, when a clearer telling after it is of a step the world then no longer allows
(:func:`overruled`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from agents.story_learning.world_needs import WorldNeeds

__all__ = ["Step", "StoryReading", "StoryRules", "overruled", "read_in_order", "read_story"]

Place = tuple[str, frozenset]
"""An entry's kind (:attr:`~agents.story_learning.grounding.WorldWords.kinds`: ``in``,
``out``, ``at``, ``outcome`` or ``none``) and its buildings."""


@dataclass(frozen=True)
class StoryRules:
    """What a story's reading in order needs: the sentences' cosines and the world's rules."""

    by_entry: np.ndarray
    """Sentence row -> its cosine to each entry (read, never written)."""
    at_place: Mapping[tuple[int, int | None], np.ndarray]
    """(sentence row, building) -> a bare sentence's cosines told there ("I left." in the bank
    read as "I left the bank.")."""
    places: Sequence[Place]
    """Entry -> its kind and buildings."""
    voting: Sequence[int]
    """The entries that take votes (every one but the shortcuts)."""
    nothing: int
    """The entry of what is no action."""
    wants: Sequence[frozenset[str]]
    """Entry -> the items it needs."""
    gives: Sequence[frozenset[str]]
    """Entry -> the items it gains."""
    needs: WorldNeeds
    """The world's rules: where the errand starts and ends."""
    told_in: Sequence[int | None]
    """Sentence row -> the building it says it is told in ("At the pharmacy, ..."), if any."""
    two_steps: Mapping[int, int]
    """Sentence row -> the building it tells going into or out of as well as its step."""
    unnamed: Sequence[Mapping[int, int]]
    """Sentence row -> entry -> the alike entry it may be read as (the kind unnamed)."""
    denies: np.ndarray | None
    """Sentence row -> whether it denies ("She would not prescribe anything.")."""
    denying: Mapping[int, float]
    """Entry -> the share of its world sentences that deny."""
    floor: float
    """A sentence less near every entry than this votes nothing."""
    margin: float
    """How much less near than its nearest an entry the story fits may be."""

    @property
    def start(self) -> int | None:
        """Where the world's errand starts (``None``: outside)."""
        inside = int(self.needs.world.states[0].inside)
        return None if inside < 0 else inside

    def here(self, row: int, where: int | None) -> int | None:
        """The building a sentence is told in, when the story has the teller at ``where``."""
        told = self.told_in[row]
        return self.two_steps.get(row, where if told is None else told)

    def allows(self, entry: int, row: int, where: int | None) -> bool:
        """Whether the world allows ``entry`` in sentence ``row`` told with the teller at
        ``where`` (:func:`told_after`)."""
        return told_after(self.places[entry], where, self.here(row, where))


@dataclass(frozen=True)
class Step:
    """A sentence read in its story's order, where it found the teller and left them."""

    row: int
    before: int | None
    after: int | None
    cosine: float
    """Its cosine to the entry it was read as."""


@dataclass(frozen=True)
class StoryReading:
    """One reading of a story's sentences in order."""

    chosen: dict[int, int]
    """Sentence row -> the entry it is read as."""
    rows: dict[int, np.ndarray]
    """The bare sentences read as told where the teller was: their cosines told there."""
    unfit: frozenset[int]
    """The sentences whose entry the world does not allow where they are told."""
    ruled_out: dict[int, frozenset[int]]
    """Sentence row -> the other entries the world does not allow where it is told."""
    lacking: dict[int, dict[int, frozenset[str]]]
    """Sentence row -> other entry -> what that entry needs that the story may not have gained."""
    steps: tuple[Step, ...]
    """The sentences read, in order (not those after the errand's end, nor the silent ones)."""
    silent: frozenset[int]
    """The sentences read as nothing because a clearer telling overruled them."""


def read_story(order: Sequence[int], rules: StoryRules) -> StoryReading:
    """The story's sentences (rows, in the story's order) read in order
    (:func:`read_in_order`), and read again with each sentence a clearer telling after it
    overrules (:func:`overruled`) read as nothing, until none does."""
    reading = read_in_order(order, rules)
    while (weaker := overruled(reading, rules)) is not None:
        reading = read_in_order(order, rules, reading.silent | {weaker})
    return reading


def overruled(reading: StoryReading, rules: StoryRules) -> int | None:
    """The sentence whose step a clearer telling after it overrules, if any.

    A sentence is read as the step nearest it, or, that step not allowed where the story has
    the teller, as that step anyway or as its opposite ("I leave house early." as going into
    the house): the world allows it only because of the last step that moved the teller. If
    the world allowed the nearest step where the teller was before that move, and the
    sentence is nearer its step than the move's sentence is to its own, the move is the
    weaker telling ("So, Tomek, story of my Friday." read as leaving the house) and is read
    as nothing. A sentence read as another step the story fits ("The doctor twisted it this
    way and that." after going into the doctor's office, nearest going in, read as the
    examination) overrules nothing."""
    last: Step | None = None
    for step in reading.steps:
        nearest = int(rules.by_entry[step.row].argmax())
        cosine = float(rules.by_entry[step.row, nearest])
        if (last is not None and cosine >= rules.floor and cosine > last.cosine
                and _as_nearest(rules.places, reading.chosen[step.row], nearest)
                and not rules.allows(nearest, step.row, step.before)
                and rules.allows(nearest, step.row, last.before)):
            return last.row
        if step.after != step.before:
            last = step
    return None


def _as_nearest(places: Sequence[Place], chosen: int, nearest: int) -> bool:
    """Whether an entry read is the nearest one or its opposite (going into the building the
    nearest goes out of, or out of the one it goes into)."""
    kind, buildings = places[chosen]
    near_kind, near_buildings = places[nearest]
    return chosen == nearest or ({kind, near_kind} == {"in", "out"}
                                 and buildings == near_buildings)


def read_in_order(order: Sequence[int], rules: StoryRules,
                  silent: frozenset[int] = frozenset()) -> StoryReading:
    """One reading of the story's sentences (rows, in the story's order); ``silent``: the
    sentences read as nothing.

    Among the entries within :attr:`StoryRules.margin` of a sentence's nearest, those the
    world allows next win: one does not leave a building one is not in, nor go into the one
    one is in ("I left." in the clinic is leaving the clinic); then those taken where the
    teller is, or where the sentence says it is told (:attr:`StoryRules.told_in`); then those
    whose preconditions are held, and of them the one that needs most of what is held
    ("Bought the pills." after a prescription is the strong purchase; with none, the weak
    one). A sentence nearest going into a building is never read as leaving it. A denial
    nearest an outcome is the outcome whose world sentences deny most. A bare sentence
    inside a building is read as told there, when its nearest entry so read is leaving that
    building. Once the votes so far have brought the teller to the world's goal, the errand
    is over: every later sentence is read as nothing. A sentence under the floor, or read as
    a step the world does not allow where it is told, takes the teller nowhere and gains
    nothing."""
    places, nothing, wants = rules.places, rules.nothing, rules.wants
    chosen: dict[int, int] = {}
    rows: dict[int, np.ndarray] = {}
    unfit: set[int] = set()
    ruled_out: dict[int, frozenset[int]] = {}
    lacking: dict[int, dict[int, frozenset[str]]] = {}
    steps: list[Step] = []
    held: set[str] = set(rules.needs.start_held)  # what the world's errand starts with
    where = rules.start  # and where
    maybe: set[str] = set(held)  # what some reading of the story so far gained
    for i in order:
        if rules.needs.ends_errand(where, held):  # the errand is over: the
            chosen[i] = nothing  # world does nothing more ("Love, Grandma.")
            ruled_out[i] = frozenset(e for e in rules.voting if e != nothing)
            continue
        if i in silent:  # a clearer telling after it overruled it
            chosen[i] = nothing
            continue
        row = rules.by_entry[i]
        pick = int(row.argmax())
        here = rules.here(i, where)
        there = rules.at_place.get((i, where))  # a bare step, not a bare greeting
        if (there is not None and row.max() >= rules.floor
                and leaves(places[int(there.argmax())], where)):
            row = rows[i] = there  # "I left." in the bank is leaving the bank
            pick = int(there.argmax())
        near = [int(e) for e in np.flatnonzero(row >= row[pick] - rules.margin)
                if not leaves_by(places[int(e)], places[pick])]  # going in is not leaving
        other = [rules.unnamed[i][e] for e in near if e in rules.unnamed[i]]  # kind unnamed
        near += [e for e in other if e not in near]
        fitting = [e for e in near if told_after(places[e], where, here)] or near
        held_fit = [e for e in fitting if wants[e] <= held] or fitting
        pick = max(held_fit, key=lambda e: (
            here in places[e][1], len(wants[e] & held), row[e], -e))
        if (rules.denies is not None and rules.denies[i]
                and places[pick][0] == "outcome"):  # a denial is the outcome that denies
            outcomes = [e for e in held_fit if places[e][0] == "outcome"]
            pick = max(outcomes, key=lambda e: (rules.denying[e], row[e], -e))
        chosen[i] = pick
        own = wants[pick]
        fits = told_after(places[pick], where, here) and own <= maybe
        if not fits:
            unfit.add(i)
        ruled_out[i] = frozenset(e for e in rules.voting if e != pick
                                 and not told_after(places[e], where, here))
        lacking[i] = {e: wants[e] - own - maybe for e in rules.voting
                      if e != pick and not wants[e] - own <= maybe}
        before = where
        if row[pick] >= rules.floor and fits:  # else it votes nothing, or a step the
            held |= rules.gives[pick]  # world does not allow there: it takes the teller
            maybe.update(*(rules.gives[e] for e in near))  # nowhere and gains nothing
            where = after(places[pick], where)
        steps.append(Step(i, before, where, float(row[pick])))
    return StoryReading(chosen, rows, frozenset(unfit), ruled_out, lacking, tuple(steps),
                        frozenset(silent))


def leaves(entry: Place, where: int | None) -> bool:
    """Whether the entry is going out of ``where``."""
    kind, buildings = entry
    return kind == "out" and where in buildings


def can_follow(entry: Place, where: int | None) -> bool:
    """Whether the world allows the entry where the teller is (``None``: outside)."""
    kind, buildings = entry
    if kind == "in":
        return where not in buildings
    if kind == "out":
        return where in buildings
    if kind == "outcome":
        return where in buildings
    return True  # an action in a building: its going in may be untold


def told_after(entry: Place, where: int | None, here: int | None) -> bool:
    """Whether the world allows the entry in a sentence told in building ``here`` while the
    story had the teller at ``where`` (:func:`can_follow`): "At the pharmacy, Ruben buys his
    medication." right after the doctor's prescription is told in the pharmacy, its going in
    untold, and is no prescription; going into a building is read from ``where``."""
    return can_follow(entry, where if entry[0] == "in" else here)


def leaves_by(entry: Place, nearest: Place) -> bool:
    """Whether the entry goes out of a building that the ``nearest`` entry goes into."""
    return entry[0] == "out" and nearest[0] == "in" and bool(entry[1] & nearest[1])


def after(entry: Place, where: int | None) -> int | None:
    """Where the teller is after the entry."""
    kind, buildings = entry
    if kind == "out":
        return None
    if kind in ("in", "at") and where not in buildings:
        return min(buildings, key=int) if buildings else where
    return where
