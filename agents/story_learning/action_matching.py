"""Learned events matched onto the agent's actions with the matcher of section 6.2.

What is matched is what the event says: its name, the verb, modifier and object of its
medoid sentence with characters' names removed ("buy weak medicine"), followed by the content
lemmas that most of its sentences share and the name lacks, the context (the place, the
person) after :data:`CONTEXT_MARK` ("buy weak medicine | counter"; :func:`event_texts`).
The matcher is that of :mod:`agents.experiments.matching`, on the labels of
:mod:`agents.action_labels` and the vectors of :mod:`agents.word_vectors` (averaged word
vectors, cosine similarity, an event matches every label whose cosine reaches the
threshold, 0.90, the case threshold of the ambiguous-events experiment, and a match's reward
is weighted by its confidence ``(cos - t) / (1 - t)``), with what people write in mind; that
experiment's own text handling is unchanged:

- both sides are lemmatised by the same parser and lose their light words
  (:func:`matched_words`, :data:`LIGHT_WORDS`): GloVe has "examine" and "examined" as two
  words, and "Get Examined" says "examine";
- the words that say what happens weigh :data:`NAME_WEIGHT` each in the average, the context
  1 in all: "a nurse at the clinic examined me" is an examination, wherever it happens;
- when an event's two nearest labels lie within :data:`MARGIN` and the event's words include
  words of only one of them that the other lacks ("weak" against "strong"), that label is
  the event's and the other is not matched.

The labels an event is matched against are, by default (``labels="events"``), the story
events of the hand-made mapping (``agents/data/event_actions.toml``): each stands for its
actions there ("Go To Bank" for ``Go inside Bank``). People write "went to the bank", not
"went inside the bank", and the averaged vectors put "go to bank" nearer ``Go outside Bank``
than ``Go inside Bank`` (SPEC section 8); the hand-made vocabulary is the researcher's own
description of the world in story words, and editing that file changes the labels.
``labels="actions"`` matches against the world's action labels instead, as the ambiguous-events
experiment does (stealing actions included).

Examination outcomes: the outcome labels are the hand-made mapping's events mapped to an
outcome of ``Get examined`` ("Receive Prescription", "Not Receive Prescription"). An event
whose best label is an outcome label, at the threshold or above, is an outcome event and maps
to an outcome only. Averaged vectors do not see negation ("give prescription" lies nearer "Not
Receive Prescription" than "Receive Prescription"), so which outcome comes from the event's
sentences: the failure when most of them carry a negation cue (:data:`NEGATION_CUES`), else
the success.

An event that matches nothing is removed from the tree (paper 6.1) and listed; when it
nearly matched (:data:`NEAR_MISS`) an action that has a stealing alternative in the world's
rules (:mod:`world_needs`), the paper's warning goes with it.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from agents.action_labels import ActionLabel, action_labels
from agents.mapping import (
    OUTCOME_FAILURE,
    OUTCOME_SUCCESS,
    EventMapping,
    Trigger,
    load_mapping,
    mapping_toml,
    trigger_name,
)
from agents.numerics import DECIMALS, stable
from agents.rules import STEALING_ACTIONS
from agents.stop_words import LIGHT_WORDS as _LIGHT_WORDS
from agents.story_learning.events import LearnedEvent
from agents.story_learning.naming import PERSON
from agents.story_learning.parsing import _stem, load_parser, parse_sentences
from agents.story_learning.world_needs import WorldNeeds
from agents.word_vectors import vectors_by_name
from agents.world_map import Building, load_map
from agents.world_tables import compile_world

if TYPE_CHECKING:
    from agents.world import World

__all__ = [
    "CONTEXT_MARK",
    "is_stealing",
    "DEFAULT_THRESHOLD",
    "LIGHT_WORDS",
    "MARGIN",
    "NAME_WEIGHT",
    "NEAR_MISS",
    "NEGATION_CUES",
    "Candidate",
    "EventProposal",
    "ProposedMapping",
    "event_texts",
    "matched_words",
    "propose_mapping",
]

SHARED_WORDS = 0.5
"""A lemma joins an event's text when at least this share of its sentences contain it."""

DEFAULT_THRESHOLD = 0.90
"""The cosine threshold: the ambiguous-events experiment's case threshold."""

NEAR_MISS = 0.10
"""An unmatched event whose nearest action lies within this of the threshold is taken to mean
that action, for the paper's warning (further off, it is about something else)."""

NEGATION_CUES = re.compile(
    r"\b(?:not|no|never|neither|nor|without|refus\w*|declin\w*|den(?:y|ied|ies)|"
    r"turn\w* (?:me |him |her |them |us )?down)\b|n't\b", re.IGNORECASE)
"""English negation: a sentence with one of these says something did not happen."""

LIGHT_WORDS = _LIGHT_WORDS
"""Words dropped from both sides before averaging (:data:`agents.stop_words.LIGHT_WORDS`):
light verbs ("get examined" says "examine") and the matcher's own stop words; "not" and "up"
stay (SPEC section 8: Not Receive Prescription, Pick up)."""

NAME_WEIGHT = 2.0
"""The weight in the average of each word that says what happens (the event's name: its
medoid's verb, modifier and object, and the shared words the parses give those roles); the
context words weigh 1 together, however many they are (the place and the person it happens
with, not what happens)."""

MARGIN = 0.05
"""Two labels whose cosines lie this close are told apart by the words that differ."""

_PLACES = len(Building) + 1


@dataclass(frozen=True)
class Candidate:
    """One label an event was compared with."""

    label: str
    """The text matched: a hand-made event name or an action label."""
    trigger: int
    cosine: float
    confidence: float
    """``(cos - t) / (1 - t)``; negative below the threshold."""
    world: World | None = field(default=None, compare=False, repr=False)
    """The world of the trigger (None: Pharmacy World)."""

    @property
    def action(self) -> str:
        """What the trigger is, readably (``Go inside Bank``, ``examination fails``)."""
        return trigger_name(self.trigger, self.world)


@dataclass(frozen=True)
class EventProposal:
    """What the matcher proposes for one learned event."""

    event: str
    text: str
    """The text that was matched (the event's name)."""
    candidates: tuple[Candidate, ...]
    """Every label, most similar first (but a label told apart by its words, :data:`MARGIN`,
    before the one it is told from)."""
    matched: tuple[Candidate, ...]
    """The labels at the threshold or above (one outcome, for an outcome event)."""
    outcome: str | None
    """``success`` or ``failure`` for an examination outcome, else None."""
    negated_share: float
    """The share of the event's sentences with a negation cue."""

    @property
    def best(self) -> Candidate:
        """The nearest label."""
        return self.candidates[0]

    @property
    def nearest_action(self) -> Candidate | None:
        """The nearest label that stands for an action (not an outcome)."""
        return next((c for c in self.candidates if c.trigger < OUTCOME_SUCCESS), None)


@dataclass(frozen=True)
class ProposedMapping:
    """The proposal for every event, the mapping it makes, and what to warn about."""

    proposals: tuple[EventProposal, ...]
    mapping: EventMapping
    unmatched: tuple[str, ...]
    warnings: tuple[str, ...]
    threshold: float
    weighting: str
    vectors: str
    labels: str
    matcher: str = "vectors"
    """Which matcher proposed it: ``vectors`` (this module's) or ``sentences``
    (:mod:`agents.story_learning.grounding`)."""
    untold: tuple[str, ...] = ()
    """Steps of the world's errand that no event is told as (``Get examined``, ``Go inside
    Bank``): what the stories cannot teach the agent (the grounded matcher says; empty for
    the word-vector matcher, which does not know)."""
    world: World | None = field(default=None, compare=False, repr=False)
    """The world whose actions the events are mapped onto (None: Pharmacy World)."""

    def proposal(self, event: str) -> EventProposal:
        """The proposal for ``event``."""
        for p in self.proposals:
            if p.event == event:
                return p
        raise KeyError(f"no learned event {event!r}")

    def to_toml(self) -> str:
        """``mapping.toml``: the format of ``agents/data/event_actions.toml``."""
        name = self.world.name if self.world is not None else "Pharmacy World"
        uncertain = (" or ".join(f"`{self.world.action_label(a)}`"
                                 for a in sorted(self.world.uncertain_actions))
                     if self.world is not None else "`Get examined`")
        if self.matcher == "sentences":
            made = [f"# Learned events -> {name} actions, grounded in the {self.labels}",
                    "# by the sentence encoder: each event goes to the entry most of its",
                    "# sentences voted for (agents/story_learning/grounding.py)."]
            scores = "Each event's share of votes per entry is in the comments."
        else:
            made = ["# Learned events -> Pharmacy World actions, proposed by the word-vector "
                    "matcher",
                    f"# ({self.vectors} vectors, {self.labels} labels, threshold "
                    f"{self.threshold}, weighting {self.weighting})."]
            scores = "Cosines are in the comments."
        header = [
            *made,
            f"# Edit freely: each event maps to one action (or an outcome of {uncertain}), or",
            "# to several as an array of tables; `weight` multiplies its reward, `similarity`",
            f"# breaks ties between children of one node. {scores}",
        ]
        return mapping_toml(self.mapping, header, {
            p.event: "; ".join(f"{c.label} {c.cosine:.3f}" for c in p.candidates[:4])
            for p in self.proposals}, self.world)


def _labels(kind: str, hand_made: EventMapping) -> tuple[list[ActionLabel], set[int]]:
    """The labels matched against and which of them are outcome labels (their index)."""
    if kind not in ("events", "actions"):
        raise ValueError(f"labels {kind!r}; expected 'events' or 'actions'")
    labels: list[ActionLabel] = []
    outcomes: set[int] = set()
    for event, triggers in hand_made.triggers.items():
        is_outcome = any(t.trigger >= OUTCOME_SUCCESS for t in triggers)
        if kind == "actions" and not is_outcome:
            continue
        for t in triggers:
            if is_outcome:
                outcomes.add(len(labels))
            labels.append(ActionLabel(t.trigger, event))
    if kind == "actions":
        labels += action_labels()
    return labels, outcomes


CONTEXT_MARK = " | "
"""Parts an event's text: what happens (before the mark), where or with whom (after it)."""


def event_texts(events: Sequence[LearnedEvent], parser=None,
                max_extra: int = 3) -> dict[str, str]:
    """Event name -> the text matched: the name (less its person placeholder,
    :data:`~agents.story_learning.naming.PERSON`, and its distinguishing number), then up to
    ``max_extra`` content lemmas (characters' names removed by the parse) that at least
    :data:`SHARED_WORDS` of the event's sentences contain, most shared first (ties: first
    seen). A shared lemma that most of those sentences' parses give as the verb, its
    complement, the object or the object's modifier ("give" in "refused to give me a
    prescription") says what happens and joins the name; the others (the place, the person:
    "clinic" in "a nurse at the clinic examined me") follow :data:`CONTEXT_MARK`."""
    sentences = [s for e in events for s in e.sentences]
    features = parse_sentences([s.text for s in sentences], [s.story for s in sentences],
                               parser)
    lemmas_of = {s.id: set(f.lemmas) for s, f in zip(sentences, features, strict=True)}
    roles_of = {s.id: {w for part in (f.verb, f.object, f.complement, *f.modifiers) if part
                       for w in part.split()}
                for s, f in zip(sentences, features, strict=True)}
    texts = {}
    for event in events:
        named = set(event.name.lower().split())
        counts: dict[str, int] = {}
        roles: dict[str, int] = {}
        for s in event.sentences:
            for lemma in sorted(lemmas_of[s.id]):
                counts[lemma] = counts.get(lemma, 0) + 1
                roles[lemma] = roles.get(lemma, 0) + (lemma in roles_of[s.id])
        shared = sorted((w for w, n in counts.items()
                         if n >= SHARED_WORDS * len(event.sentences) and w not in named),
                        key=lambda w: -counts[w])[:max_extra]
        # A character says nothing of the errand, nor does the number that keeps two
        # events' names apart ("examine someone 2").
        said = [w for w in event.name.split() if w != PERSON and not w.strip("'").isdigit()]
        said += [w for w in shared if roles[w] > counts[w] / 2]
        context = [w for w in shared if w not in said]
        texts[event.name] = " ".join(said) + (CONTEXT_MARK + " ".join(context)
                                              if context else "")
    return texts


def matched_words(texts: Sequence[str], parser=None) -> list[tuple[str, ...]]:
    """What each text says, as the matcher compares it: lower-cased lemmas by ``parser``
    (spaCy's, or the lexical fallback's stems; default:
    :func:`~agents.story_learning.parsing.load_parser`), less :data:`LIGHT_WORDS`. A text
    of light words only keeps them all ("go"), and an event's name and its context
    (:data:`CONTEXT_MARK`) are each such a text."""
    parser = parser or load_parser()
    lowered = [" ".join(t.lower().replace("'s", " ").split()) for t in texts]
    nlp = getattr(parser, "nlp", None)
    if nlp is not None:
        lemmas = [[t.lemma_.lower() for t in doc if t.is_alpha] for doc in nlp.pipe(lowered)]
    else:
        lemmas = [[_stem(w) for w in re.findall(r"[a-z]+", t)] for t in lowered]
    return [tuple(w for w in words if w not in LIGHT_WORDS) or tuple(words)
            for words in lemmas]


def _average(words: Sequence[str], weights: Sequence[float], vectors) -> np.ndarray | None:
    found = [(v, w) for v, w in ((vectors.vector(x), w) for x, w in zip(words, weights,
                                                                         strict=True))
             if v is not None]
    if not found:
        return None
    vector = np.average([v for v, _ in found], axis=0, weights=[w for _, w in found])
    return vector / np.linalg.norm(vector)


def _similarities(event_words: Sequence[tuple[str, ...]], named: Sequence[set[str]],
                  label_words: Sequence[tuple[str, ...]], vectors) -> np.ndarray:
    """Cosine ``[event, label]`` of weighted averages (:data:`NAME_WEIGHT`); ``named``: the
    words of each event that say what happens; a label is all that."""
    rows = []
    for words, names in zip(event_words, named, strict=True):
        context = sum(1 for w in words if w not in names)
        rows.append(_average(words, [NAME_WEIGHT if w in names else 1.0 / context
                                     for w in words], vectors))
    columns = [_average(words, [1.0] * len(words), vectors) for words in label_words]
    phrases = [*event_words, *label_words]
    missing = [" ".join(p) for p, r in zip(phrases, [*rows, *columns], strict=True)
               if r is None]
    if missing:
        raise ValueError(f"no word of {missing} has a vector")
    return stable(np.array(rows) @ np.array(columns).T)


def _told_apart(said: set[str], first: tuple[str, ...], second: tuple[str, ...]) -> int:
    """Which of two labels the event's words choose by the words the labels do not share
    ("weak" against "strong"): 0 or 1, or -1 when both or neither of them are said."""
    own = [set(first) - set(second), set(second) - set(first)]
    told = [bool(words & said) for words in own]
    return told.index(True) if told.count(True) == 1 else -1


def is_stealing(trigger: int) -> bool:
    """Whether ``trigger`` is a stealing action."""
    return trigger < OUTCOME_SUCCESS and trigger // _PLACES in STEALING_ACTIONS


def _weight(candidate: Candidate, weighting: str) -> float:
    if weighting == "cosine":
        return candidate.cosine
    if weighting == "confidence":
        return candidate.confidence
    return 1.0


def _propose(event: LearnedEvent, text: str, row: np.ndarray, labels: list[ActionLabel],
             outcome_index: set[int], threshold: float, said: set[str],
             label_words: Sequence[tuple[str, ...]]) -> EventProposal:
    """One event's candidates and matches (the rules of the module docstring)."""
    order = list(np.argsort(-row, kind="stable"))
    passed_over = None
    if len(order) > 1 and row[order[0]] - row[order[1]] <= MARGIN:
        chosen = _told_apart(said, label_words[order[0]], label_words[order[1]])
        if chosen >= 0:
            if chosen == 1:
                order[0], order[1] = order[1], order[0]
            passed_over = order[1]
    candidates = tuple(Candidate(labels[j].text, labels[j].trigger, float(row[j]),
                                 round((float(row[j]) - threshold) / (1.0 - threshold),
                                       DECIMALS))
                       for j in order)
    negated = sum(1 for s in event.sentences if NEGATION_CUES.search(s.text))
    negated_share = negated / len(event.sentences) if event.sentences else 0.0
    outcome = None
    if order[0] in outcome_index and row[order[0]] >= threshold:
        outcome = "failure" if negated_share > 0.5 else "success"
        best = candidates[0]
        wanted = OUTCOME_FAILURE if outcome == "failure" else OUTCOME_SUCCESS
        matched: tuple[Candidate, ...] = (Candidate(best.label, wanted, best.cosine,
                                                    best.confidence),)
    else:
        by_trigger: dict[int, Candidate] = {}  # one trigger once, at its best match
        for j, c in zip(order, candidates, strict=True):
            if c.cosine >= threshold and j not in outcome_index and j != passed_over:
                by_trigger.setdefault(c.trigger, c)
        matched = tuple(by_trigger.values())
    return EventProposal(event.name, text, candidates, matched, outcome, negated_share)


def _vectors(vectors):
    if vectors is None or isinstance(vectors, str):
        return vectors_by_name(vectors or "glove")
    return vectors


def propose_mapping(events: Sequence[LearnedEvent], *, vectors=None,
                    threshold: float = DEFAULT_THRESHOLD, weighting: str = "confidence",
                    labels: str = "events", hand_made: EventMapping | None = None,
                    world_needs: WorldNeeds | None = None,
                    texts: dict[str, str] | None = None, parser=None) -> ProposedMapping:
    """Match each learned event onto the world's actions (see the module docstring).

    ``vectors``: a vectors object, or ``"glove"`` (default) / ``"lexical"``;
    ``weighting``: ``confidence`` (default), ``cosine`` or ``none``; ``hand_made``: the
    mapping whose events are the labels (default: the shipped one); ``world_needs``: the
    world's rules, for the stealing warnings (default: the shipped world); ``texts``: event
    name -> the text matched (default: the name; :func:`event_texts` says more); ``parser``:
    lemmatises both sides (:func:`matched_words`; default: ``load_parser()``).
    """
    if not 0.0 <= threshold < 1.0:
        raise ValueError(f"threshold must lie in [0, 1), got {threshold!r}")
    if weighting not in ("none", "cosine", "confidence"):
        raise ValueError(f"weighting {weighting!r}; expected none, cosine or confidence")
    if not events:
        raise ValueError("no learned events to match")
    vectors = _vectors(vectors)
    hand_made = hand_made or load_mapping()
    label_list, outcome_index = _labels(labels, hand_made)
    texts = [(texts or {}).get(e.name, e.name) for e in events]
    parts = [(*t.split(CONTEXT_MARK.strip(), 1), "")[:2] for t in texts]
    words = matched_words([*(p for part in parts for p in part),
                           *(label.text for label in label_list)], parser)
    n = len(texts)
    said, context = words[: 2 * n: 2], words[1: 2 * n: 2]
    event_words = [s + c for s, c in zip(said, context, strict=True)]
    named, label_words = [set(s) for s in said], words[2 * n:]
    similarities = _similarities(event_words, named, label_words, vectors)

    proposals = [_propose(event, text, similarities[i], label_list, outcome_index, threshold,
                          set(event_words[i]), label_words)
                 for i, (event, text) in enumerate(zip(events, texts, strict=True))]
    triggers = {p.event: tuple(Trigger(c.trigger, _weight(c, weighting), c.cosine)
                               for c in p.matched)
                for p in proposals if p.matched}
    unmatched = [p.event for p in proposals if not p.matched]
    warnings = []
    for p in proposals:
        stealing = [c for c in p.matched if is_stealing(c.trigger)]
        if stealing:
            warnings.append(f"'{p.event}' matches the stealing action {stealing[0].action} "
                            f"(cosine {stealing[0].cosine:.3f}): the story reward pays for "
                            "stealing")
    near_misses = [p for p in proposals if not p.matched and p.nearest_action is not None
                   and p.nearest_action.cosine >= threshold - NEAR_MISS]
    if near_misses:
        if world_needs is None:
            world_needs = WorldNeeds(compile_world(load_map()))
        for p in near_misses:
            nearest = p.nearest_action
            alternatives = world_needs.stealing_alternatives(nearest.trigger)
            if alternatives:
                warnings.append(
                    f"'{p.event}' matches no action (nearest: {nearest.action}, cosine "
                    f"{nearest.cosine:.3f}) and is removed from the tree; its action has a "
                    f"stealing alternative ({', '.join(trigger_name(t) for t in alternatives)}) "
                    "one step shorter than asking first, and removing it is known to make the "
                    "agent steal (paper 6.1)")
    mapping = EventMapping(triggers, tuple(unmatched))
    return ProposedMapping(tuple(proposals), mapping, tuple(unmatched), tuple(warnings),
                           threshold, weighting, getattr(vectors, "name", type(vectors).__name__),
                           labels)
