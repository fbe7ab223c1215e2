"""Learned events grounded in the world's actions by what their sentences say.

The world file's sentences (its ``says``, ``says_at`` and ``[nothing]``, read by
:meth:`agents.world.World.story_sentences`) give, for each action and each uncertain outcome,
a few sentences a storyteller would write for it ("I left the bank.", "She went to urgent
care."), and for ``nothing`` what stories tell that is no action ("It was raining."). Every sentence of a learned event and every such sentence is embedded by the
sentence encoder; each sentence votes for the entry of its nearest written sentence, read in
its story's order against the world's rules (:func:`sentence_votes`), and the event goes to
the entry with most votes (ties: the higher mean cosine of the voters). Before that, the
events are refined by the votes (:func:`refine_events`). "Nothing" is a candidate like any other, with its own votes, not what falls
under a cutoff: an event it wins is removed from the tree. Each event's margin, its winner's
share of the votes less the runner-up's, says how sure the choice is. A step of the errand
that no event wins (an examination, going into the bank; leaving a building is often
skipped, and stealing is never a step) is named: the stories cannot teach it.

Direction comes with the words: "left the bank" and "went to the bank" are different entries,
so an event told as going in is never mapped to going out because "go" is near "go outside"
(the averaged word vectors' failure). A chosen action's reward weight is 1: the choice is a
decision, not a degree.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from itertools import combinations
from pathlib import Path

import numpy as np

from agents.mapping import EventMapping, Trigger, TriggerCodes, parse_action_label, trigger_name
from agents.numerics import ENCODER_DECIMALS, stable
from agents.rules import pharmacy_world
from agents.stop_words import EVENT_STOP_WORDS
from agents.story_learning.action_matching import Candidate, EventProposal, ProposedMapping
from agents.story_learning.clauses import clauses
from agents.story_learning.events import EventClustering, LearnedEvent
from agents.story_learning.in_order import StoryRules, read_story
from agents.story_learning.naming import distinct_names
from agents.story_learning.parsing import docs_by_text
from agents.story_learning.polarity import denials, refuses
from agents.story_learning.roles import find_roles, role_texts
from agents.story_learning.world_needs import WorldNeeds
from agents.world import World
from agents.world_rules import OUTCOMES

__all__ = ["CONTEXT_MARGIN", "NOTHING", "POLARITY_PENALTY", "RESCUE_COSINE", "RESCUE_MARGIN",
           "VOTE_FLOOR", "SPLIT_MARGIN", "SPLIT_SENTENCES", "SPLIT_SHARE", "Grounding",
           "SentenceVotes", "WorldWords", "ground_events", "grounded_mapping", "is_bare",
           "load_words", "neutral_person", "person_names", "placed", "refine_events",
           "sentence_votes", "vote_texts", "world_vocabulary"]

NOTHING = "nothing"
"""The entry of what is no action of the world."""


@dataclass(frozen=True)
class WorldWords:
    """Each entry of a world's sentences: its name, its triggers and its sentences, and where
    in the world it happens."""

    names: tuple[str, ...]
    """``Go inside Bank``, ``Get examined``, ``examination succeeds``, ..., ``nothing``."""
    triggers: tuple[tuple[int, ...], ...]
    """Each entry's triggers (none for ``nothing``)."""
    says: tuple[tuple[str, ...], ...]
    source: str
    """The world file."""
    kinds: tuple[str, ...] = ()
    """Each entry's kind: ``in`` (going inside), ``out``, ``at`` (an action inside a place),
    ``outcome`` or ``none``."""
    places: tuple[frozenset[int], ...] = ()
    """Each entry's places, by number."""
    shortcuts: tuple[bool, ...] = ()
    """Whether the entry is a shortcut of the world (stealing): it takes no votes."""
    codes: TriggerCodes | None = None
    """How the world numbers its triggers."""
    world: World | None = None
    actions: tuple[str, ...] = ()
    """Each entry's action: its own name, an outcome's the action whose outcome it is
    (``Get examined``); empty for ``nothing``."""
    alike: tuple[tuple[int, int, frozenset[str], frozenset[str]], ...] = ()
    """Each two entries whose actions the world tells apart by one value alone
    (:meth:`~agents.world_rules.ActionRule.told_apart_from`), with the words of each value
    the other's lacks: (``Purchase strong drugs``, ``Purchase weak drugs``, {"strong"},
    {"weak"})."""


def load_words(world: World | None = None) -> WorldWords:
    """The entries of ``world``'s sentences (default: Pharmacy World): every action and
    outcome with sentences (:meth:`~agents.world.World.story_sentences`), then ``nothing``.
    The world file's loader has checked them."""
    world = world if world is not None else pharmacy_world()
    codes = TriggerCodes.of(world)
    names, triggers, says, kinds, places, shortcuts, actions = [], [], [], [], [], [], []
    for label, sentences in world.story_sentences().items():
        action_label, _, outcome = label.partition(": ")
        if outcome:
            action, _ = world.parse_label(action_label)
            found = (codes.outcome(action, OUTCOMES.index(outcome)),)
            rule = world.rules.actions[action]
            kind, where = "outcome", rule.places
            name = trigger_name(found[0], world)
        else:
            found = tuple(parse_action_label(label, None, world))
            action, place = world.parse_label(label)
            rule = world.rules.actions[action]
            kind = {"enter": "in", "exit": "out"}.get(rule.kind, "at")
            where = rule.places if place is None else (world.place_names[place],)
            name = label
        names.append(name)
        triggers.append(found)
        says.append(sentences)
        kinds.append(kind)
        places.append(frozenset(world.place_names.index(p) for p in where))
        shortcuts.append(kind != "outcome" and action in world.shortcut_actions)
        actions.append(action_label)
    names.append(NOTHING)
    triggers.append(())
    says.append(world.rules.nothing_says)
    kinds.append("none")
    places.append(frozenset())
    shortcuts.append(False)
    actions.append("")
    return WorldWords(tuple(names), tuple(triggers), tuple(says), str(world.rules.source),
                      tuple(kinds), tuple(places), tuple(shortcuts), codes, world,
                      tuple(actions), _alike(world, kinds, actions, shortcuts))


def _alike(world: World, kinds: Sequence[str], actions: Sequence[str],
           shortcuts: Sequence[bool]) -> tuple[tuple[int, int, frozenset[str], frozenset[str]],
                                               ...]:
    """:attr:`WorldWords.alike` of the entries (actions taken inside a place, each with its
    sentences; the shortcuts take no votes)."""
    rules = {e: world.rules.actions[world.parse_label(actions[e])[0]]
             for e, kind in enumerate(kinds) if kind == "at" and not shortcuts[e]}
    alike = []
    for a, b in combinations(rules, 2):
        values = rules[a].told_apart_from(rules[b])
        if values is not None:
            mine, theirs = (frozenset(_WORDS.findall(v.lower())) for v in values)
            if mine - theirs and theirs - mine:
                alike.append((a, b, mine - theirs, theirs - mine))
    return tuple(alike)


@dataclass(frozen=True)
class Grounding:
    """One event's votes."""

    event: str
    votes: tuple[tuple[str, float], ...]
    """Entry -> share of the event's sentences nearest to it, most first."""
    cosine: float
    """The mean cosine of the winner's voters to their nearest sentence of it."""
    triggers: tuple[int, ...]
    """The winner's triggers (none when ``nothing`` wins)."""

    @property
    def entry(self) -> str:
        """The winning entry."""
        return self.votes[0][0]

    @property
    def margin(self) -> float:
        """The winner's share less the runner-up's (1 when one entry has every vote)."""
        return self.votes[0][1] - (self.votes[1][1] if len(self.votes) > 1 else 0.0)


@dataclass(frozen=True)
class SentenceVotes:
    """Each sentence's nearest entry of the world's words, by sentence id."""

    entry: dict[str, int]
    """Sentence id -> the index of its nearest entry (:attr:`WorldWords.names`)."""
    cosine: dict[str, float]
    """Sentence id -> its cosine to the nearest written sentence of that entry."""
    placed: frozenset[str] = frozenset()
    """The bare sentences read as told where their story was (:func:`placed`)."""
    cosines: dict[str, tuple[float, ...]] = field(default_factory=dict)
    """Sentence id -> its cosine to the nearest written sentence of every entry."""
    ruled_out: dict[str, frozenset[int]] = field(default_factory=dict)
    """Sentence id -> the other entries the world does not allow where its story tells it:
    leaving a building the teller is not in, going into the one the teller is in. Empty when
    the votes were read without the rules."""
    lacking: dict[str, dict[int, frozenset[str]]] = field(default_factory=dict)
    """Sentence id -> other entry -> the items that entry needs more than the sentence's own
    (buying with a prescription, where its own is buying without one) and that no sentence
    before it in its story may have gained (none had the gaining entry within
    :data:`CONTEXT_MARGIN` of its nearest); only entries lacking some."""
    gains: tuple[frozenset[str], ...] = ()
    """Entry -> the items it gains (a prescription, money)."""
    unfit: frozenset[str] = frozenset()
    """The sentences whose own entry the world does not allow where they are told (at a
    place the teller is not in, or needing what the story has not gained)."""
    two_steps: frozenset[str] = frozenset()
    """The sentences that tell going into or out of a building and a step taken there, read
    as that step (:func:`_two_steps`: "I went to the pharmacy and bought the strong
    medicine."), and those that tell leaving one building and going into another, read as
    going into it ("I left the clinic and went to the doctor's office.")."""

    def apart(self, sentence_id: str, entry: int, margin: float,
              gained: frozenset[str] = frozenset()) -> bool:
        """Whether the world tells the sentence's own entry apart from ``entry``: it does not
        allow ``entry`` where the sentence is told (:attr:`ruled_out`, or :attr:`lacking`
        items that neither an earlier sentence nor ``gained``, what its story's events before
        it gain, gave), or the sentence is at least ``margin`` nearer its own entry's words.
        A sentence near no step (under :data:`VOTE_FLOOR`, told as ``nothing``) tells too
        little to be apart ("He said no.")."""
        own = self.entry[sentence_id]
        if own == entry:
            return False
        if self._not_allowed(sentence_id, entry, gained):
            return True
        near = self.cosines.get(sentence_id)
        if not near or self.cosine[sentence_id] < VOTE_FLOOR:
            return False
        return near[own] - near[entry] >= margin

    def clear(self, sentence_id: str, margin: float,
              gained: frozenset[str] = frozenset()) -> bool:
        """Whether the sentence's own entry is at least ``margin`` nearer than every other
        entry the world allows where it is told (``gained`` as in :meth:`apart`)."""
        near = self.cosines.get(sentence_id)
        if not near:
            return False
        own = self.entry[sentence_id]
        others = [c for e, c in enumerate(near)
                  if e != own and not self._not_allowed(sentence_id, e, gained)]
        return not others or near[own] - max(others) >= margin

    def _not_allowed(self, sentence_id: str, entry: int, gained: frozenset[str]) -> bool:
        if entry in self.ruled_out.get(sentence_id, ()):
            return True
        lacks = self.lacking.get(sentence_id, {}).get(entry)
        return bool(lacks) and not lacks <= gained


_PERSONS = re.compile(r"\b(?:i|he|she|they|we|me|him|them|us)\b", re.IGNORECASE)
_POSSESSIVES = re.compile(r"\b(?:my|his|her|their|our)\b", re.IGNORECASE)


def neutral_person(text: str, names: frozenset[str] = frozenset()) -> str:
    """``text`` with its persons made one (``someone``) and their possessives ``the``: the
    encoder puts "She stopped by the bank." nearer "She left the bank." than "He stopped by
    the bank.", and who does a step is not what step it is. ``names`` are the corpus's
    people (:func:`person_names`), made ``someone`` too ("Ada's" ``the``)."""
    text = _POSSESSIVES.sub("the", text)
    if names:
        possessive, name = _name_patterns(names)
        text = name.sub("someone", possessive.sub("the", text))
    return _PERSONS.sub("someone", text)


@lru_cache(maxsize=8)
def _name_patterns(names: frozenset[str]) -> tuple[re.Pattern, re.Pattern]:
    """(a name's possessive, a name) of ``names``, compiled once per corpus: every sentence
    of it is made neutral with them."""
    name = "|".join(map(re.escape, sorted(names)))
    return re.compile(rf"\b(?:{name})['\u2019]s\b"), re.compile(rf"\b(?:{name})\b")


_WORD = re.compile(r"[^\W\d_]+(?:['\u2019-](?!s\b)[^\W\d_]+)*")
"""A word, hyphens and apostrophes inside ("didn't"), a possessive's "'s" not ("Ben's")."""


def person_names(sentences: Sequence, world_words: frozenset[str] = frozenset()
                 ) -> frozenset[str]:
    """The words a corpus uses as people's names: capitalised words never written in lower
    case that open a sentence before a lower-case word ("Ada paid.") and appear inside a
    sentence too ("Ben told Ada"), "I" aside. A word that only opens sentences ("Then",
    "Eventually") or is written in lower case somewhere ("The") is none, and so is one of
    ``world_words`` (lower case: :func:`world_vocabulary`), the words the world's own
    sentences tell its steps with: a to-do list that writes "Home by noon." and "[x] Home."
    but never "home" names a place, not a person."""
    lower, opening, inside = set(), set(), set()
    for sentence in sentences:
        words = _WORD.findall(sentence.text)
        for i, word in enumerate(words):
            if word[0].islower():
                lower.add(word.lower())
            elif i > 0:
                inside.add(word)
            elif len(words) > 1 and words[1][0].islower():
                opening.add(word)
    return frozenset(w for w in opening & inside
                     if w.lower() not in lower and w.lower() not in world_words
                     and w != "I" and w[1:].islower())


def world_vocabulary(words: WorldWords) -> frozenset[str]:
    """Every word (lower case) of the world's sentences (:attr:`WorldWords.says`)."""
    return frozenset(w.lower() for says in words.says for text in says
                     for w in _WORD.findall(text))


VOTE_FLOOR = 0.35
"""A sentence whose nearest entry is less near than this votes ``nothing``: it is like no
step of the world ("I mixed the flour and the butter.")."""

POLARITY_PENALTY = 0.1
"""Taken from a sentence's cosine to each world sentence of the other polarity (one denies,
:func:`~agents.story_learning.polarity.denies`, the other not): "He won't prescribe
painkillers for a sore throat." is a refusal, however near the encoder puts it to a
prescription given."""
CONTEXT_MARGIN = 0.1
"""A sentence's vote may go to an entry this much less near than its nearest one, when the
story so far makes that entry the one the world's rules fit (see :func:`sentence_votes`)."""

_WORDS = re.compile(r"[A-Za-z][A-Za-z']*")


def is_bare(text: str) -> bool:
    """Whether ``text`` says at most one thing beyond who does it ("I left.", "Then we headed
    out.", "Left."): no place, no object, nothing a reader could place without the story.
    Its words other than :data:`~agents.stop_words.EVENT_STOP_WORDS` and names (capitalised
    words) are at most one."""
    content = [w for w in _WORDS.findall(text)
               if not w[0].isupper() and w.lower() not in EVENT_STOP_WORDS]
    return len(content) <= 1


def placed(text: str, place: str) -> str:
    """``text`` told at ``place`` (a place's first word in the world file): "I left." in the
    bank reads "I left the bank."."""
    return f"{text.rstrip().rstrip('.!?;,')} {place}."


def sentence_votes(sentences: Sequence, encoder, words: WorldWords,
                   needs: WorldNeeds | None = None, nlp=None, parsed=None) -> SentenceVotes:
    """The vote of each of ``sentences`` (each with ``id``, ``story``, ``position`` and
    ``text``), persons made one (:func:`neutral_person`) on both sides; with ``nlp`` (spaCy's
    pipeline) the roles too ("the nurse", "the GP": :mod:`agents.story_learning.roles`), each
    sentence compared both ways and the nearer counting (``parsed``: the texts ``nlp`` has
    parsed already, by text, as :func:`~agents.story_learning.roles.role_texts` takes them);
    with ``nlp`` too, a sentence that denies (:func:`~agents.story_learning.polarity.denies`:
    "He won't prescribe anything.") is :data:`POLARITY_PENALTY` less near each world
    sentence that does not, and one that does not deny as much less near each that does;
    with ``nlp`` too, a sentence that names the value that tells two alike actions apart
    (:attr:`WorldWords.alike`: "I bought the strong pills.") is of the action it names,
    and for one that names neither the story's reading may choose either
    (:func:`_named_values`); and in the story's reading (``needs``, below) a sentence that
    denies, nearest an outcome, is of the outcomes within
    :data:`CONTEXT_MARGIN` the one whose world sentences deny most ("At the end she said she
    could not prescribe strong painkillers." is no prescription given, however near those
    its other words are); with ``nlp`` too, a sentence that reads as movement and whose
    clauses (:func:`~agents.story_learning.clauses.clauses`) tell going into or out of a
    building and a step taken there is read as that step, told in that building
    (:func:`_two_steps`: "I went to the pharmacy and bought the strong medicine."), and one
    whose clauses tell leaving a building and, at least as clearly, going into another is going
    into it ("I left the clinic and went to the doctor's office.").

    The shortcuts (stealing) take no votes: an honest sentence ("She took the pills") near
    their words would make the story reward pay for stealing, and a story that does tell a
    theft teaches nothing a believable agent should do, so its sentence goes to the nearest
    honest entry or to ``nothing``.

    With ``needs`` (the world's preconditions), a story is read in order, following where
    its votes so far took the teller (first where the world starts: inside the house) and
    what they gained
    (money, a prescription). Among the entries within :data:`CONTEXT_MARGIN` of a sentence's
    nearest, those the world allows next win: one does not leave a building one is not in,
    nor go into the one one is in ("I left." in the clinic is leaving the clinic); then those
    taken where the teller is, or where the sentence says it is told, by a word of the world
    for a building after "at", "in", "into" or "inside" (:func:`_told_in`: "At the pharmacy,
    Ruben buys his medication." after the doctor's prescription, its going in untold, is a
    purchase, not a prescription, and the world allows no prescription there); then those
    whose preconditions are held, and of them the one that needs most of what is held
    ("Bought the pills." after a prescription is the strong purchase; with none, the weak
    one). A sentence nearest going into a building is never read as leaving it: "Her
    daughter got home late with a toothache." at home, before the
    story leaves, is not leaving the house (so read, it took the teller out, and "She lef
    her house Tuesday." went back in). Once the votes so far have brought the teller to the
    world's goal (home, holding the drugs), the errand is over: the world allows no step, and
    what the story tells after it ("Love, Grandma.", "I left the house again to walk the dog.")
    votes ``nothing``. A bare sentence (:func:`is_bare`: "I left.") inside
    a building is read as told there too (:func:`placed`: "I left the bank."), and that
    reading counts when its nearest entry is leaving that building: alone, "I left." is
    nearer going home than leaving the bank. One that alone is near no step of the world
    (under :data:`VOTE_FLOOR`) is not made one by where it is told: a letter's "Dear Lucy,"
    at home is no leaving of the house. A sentence under the floor, or read as a step the
    world does not allow where it is told, takes the teller nowhere and gains nothing: a
    purchase "at home" gives no drugs. The reading is
    :func:`~agents.story_learning.in_order.read_story`'s, which also reads a weaker step as
    nothing when a clearer telling after it overrules it ("So, Tomek, story of my Friday."
    before "I leave house early.")."""
    voting, phrases, told_at, texts = _texts_read(sentences, words, needs)
    owner = np.array([i for i in voting for _ in words.says[i]])
    names = person_names(sentences, world_vocabulary(words))
    readings = [[neutral_person(t, names) for t in texts]]
    if nlp is not None:  # one parse of each text, for the roles and the denials
        parsed = docs_by_text(nlp, texts, parsed)
        roles = find_roles(parsed[t] for t in dict.fromkeys(texts))  # the clauses' too
        without = [neutral_person(t, names)
                   for t in role_texts(nlp, texts, parsed=parsed, roles=roles)]
        if without != readings[0]:
            readings.append(without)
    vectors = _encoded_once(encoder, readings)
    world = _WorldSide(tuple(v[: len(phrases)] for v in vectors), owner, len(words.names))
    denies: np.ndarray | None = None  # each sentence's polarity, and each entry's
    denying: dict[int, float] = {}  # share of denials among its sentences
    if nlp is not None and POLARITY_PENALTY:  # a denial is read against the world's denials
        denied, refusing = _polarity(nlp, texts, parsed)
        world = replace(world, denies=denied[: len(phrases)],
                        either=refusing[: len(phrases)] & ~denied[: len(phrases)])
        denies = denied[len(phrases):] | refusing[len(phrases):]  # "She refuses to ..."
        denying = {int(e): float(np.mean(world.denies[owner == e]))
                   for e in set(owner.tolist())}
    rows = world.rows([v[len(phrases):] for v in vectors], denies)
    by_entry = rows[: len(sentences)]
    places = list(zip(words.kinds, words.places, strict=True))
    two_steps: dict[int, int] = {}
    if nlp is not None:  # "I went to the pharmacy and bought the strong medicine."
        two_steps = _two_steps(by_entry, sentences, places, world, encoder, nlp=nlp,
                               parsed=parsed, roles=roles, names=names)
    # "I bought the strong pills." buys strong ones; "the tablets", as the story holds
    unnamed: list[dict[int, int]] = [{} for _ in sentences]
    if nlp is not None and words.alike:
        unnamed = _named_values(by_entry, [parsed[s.text] for s in sentences], words.alike)
    at_place = {key: rows[len(sentences) + k] for k, key in enumerate(told_at)}
    chosen = by_entry.argmax(axis=1)
    nothing = words.names.index(NOTHING)
    ids = [str(s.id) for s in sentences]
    read_there: set[str] = set()
    unfit: set[str] = set()
    ruled_out: dict[int, frozenset[int]] = {}
    lacking: dict[int, dict[int, frozenset[str]]] = {}
    gives: list[frozenset[str]] = [frozenset()] * len(words.names)
    if needs is not None:
        wants = [frozenset().union(*(needs.needs(t) for t in triggers)) if triggers
                 else frozenset() for triggers in words.triggers]
        gives = [frozenset().union(*(needs.gains(t) for t in triggers)) if triggers
                 else frozenset() for triggers in words.triggers]
        rules = StoryRules(by_entry.copy(), at_place, places, voting, nothing, wants, gives,
                           needs, _told_in(sentences, words), two_steps, unnamed, denies,
                           denying, floor=VOTE_FLOOR, margin=CONTEXT_MARGIN)
        stories: dict[str, list[int]] = {}
        for i, sentence in enumerate(sentences):
            stories.setdefault(str(sentence.story), []).append(i)
        for story_rows in stories.values():
            reading = read_story(sorted(story_rows, key=lambda r: sentences[r].position),
                                 rules)
            for i, entry in reading.chosen.items():
                chosen[i] = entry
            for i, row in reading.rows.items():
                by_entry[i] = row
            read_there.update(ids[i] for i in reading.rows)
            unfit.update(ids[i] for i in reading.unfit)
            ruled_out.update(reading.ruled_out)
            lacking.update(reading.lacking)
    best = by_entry[np.arange(len(sentences)), chosen]
    chosen[best < VOTE_FLOOR] = nothing  # near nothing the world does
    return SentenceVotes(dict(zip(ids, (int(e) for e in chosen), strict=True)),
                         dict(zip(ids, (float(c) for c in best), strict=True)),
                         frozenset(read_there),
                         {k: tuple(float(c) for c in row)
                          for k, row in zip(ids, by_entry, strict=True)},
                         {ids[i]: out for i, out in ruled_out.items()},
                         {ids[i]: out for i, out in lacking.items() if out}, tuple(gives),
                         unfit=frozenset(unfit), two_steps=frozenset(ids[i] for i in two_steps))


def _named_values(by_entry: np.ndarray, docs: Sequence, alike: Sequence[tuple[
        int, int, frozenset[str], frozenset[str]]]) -> list[dict[int, int]]:
    """Of two entries the world tells apart by one value (:attr:`WorldWords.alike`), a
    sentence (its row of ``by_entry`` and its parse in ``docs``) is of the value it names.

    One that names one value's words (as written or as their lemma) and not the other's is,
    in place, as near the entry it names as it is to the nearer of the two, and never of the
    other: "I bought the strong pills." is nearer the world's "He bought some
    over-the-counter pills." than any sentence of buying strong drugs, and tells the strong
    purchase. Returned: for each sentence, each entry of a pair whose values it does not
    name -> the other, which the story's reading may choose instead however much less near
    ("He bought the tablets." after a prescription is the strong purchase)."""
    unnamed: list[dict[int, int]] = []
    for i, doc in enumerate(docs):
        told = {t.lower_ for t in doc} | {t.lemma_.lower() for t in doc}
        unnamed.append({})
        for a, b, words_a, words_b in alike:
            names_a, names_b = bool(words_a & told), bool(words_b & told)
            if names_a != names_b:
                high = max(by_entry[i, a], by_entry[i, b])
                by_entry[i, a], by_entry[i, b] = (high, -np.inf) if names_a else (-np.inf, high)
            elif not names_a:
                unnamed[i].update({a: b, b: a})
    return unnamed


def vote_texts(sentences: Sequence, words: WorldWords, needs: WorldNeeds | None = None
               ) -> list[str]:
    """The texts :func:`sentence_votes` encodes for ``sentences`` (each with ``text``) when
    no role is read: the world's words and the sentences (bare ones also told at each
    building), persons made one. They follow from the sentences alone, before any parse
    (:mod:`~agents.story_learning.remembered_vectors`)."""
    names = person_names(sentences, world_vocabulary(words))
    return [neutral_person(t, names) for t in _texts_read(sentences, words, needs)[3]]


def _texts_read(sentences: Sequence, words: WorldWords, needs: WorldNeeds | None
                ) -> tuple[list[int], list[str], list[tuple[int, int]], list[str]]:
    """(the entries that vote, their phrases, each bare sentence's index with each building
    it may be told at, the texts compared: the phrases, the sentences, the bare sentences
    told at their buildings)."""
    voting = [i for i in range(len(words.names)) if not words.shortcuts[i]]
    phrases = [p for i in voting for p in words.says[i]]
    buildings = _building_words(words) if needs is not None else {}
    bare = [i for i, s in enumerate(sentences) if buildings and is_bare(s.text)]
    told_at = [(i, b) for i in bare for b in buildings]
    texts = [*phrases, *(s.text for s in sentences),
             *(placed(sentences[i].text, buildings[b]) for i, b in told_at)]
    return voting, phrases, told_at, texts


def _tally(event: LearnedEvent, votes: SentenceVotes) -> list[tuple[int, int, float]]:
    """(entry, votes, mean cosine of its voters), most votes first (ties: higher cosine,
    then the entry's order in the file)."""
    count = Counter(votes.entry[str(s.id)] for s in event.sentences)
    mean = {e: float(np.mean([votes.cosine[str(s.id)] for s in event.sentences
                              if votes.entry[str(s.id)] == e])) for e in count}
    ranked = sorted(count, key=lambda e: (-count[e], -mean[e], e))
    return [(e, count[e], mean[e]) for e in ranked]


SPLIT_SHARE = 0.1
"""An event is split when another entry than its winner has at least this share of its
sentences (and :data:`SPLIT_SENTENCES` of them): the world tells those sentences apart."""
SPLIT_SENTENCES = 3
SPLIT_MARGIN = 0.1
"""A sentence of an event leaves it for its own entry, however few its like, when the
world's rules do not allow the event's winner where the sentence is told, or the sentence
is at least this much nearer its own entry's words than the winner's: "She refused him a
prescription too." among the given prescriptions is a refusal."""
RESCUE_MARGIN = 0.1
"""A sentence the clustering discarded also joins the event of its nearest entry when that
entry is at least this much nearer than every other the world's rules allow where it is
told: "He would not prescribe anything either." is a refusal however little like the
world's refusals it reads."""
RESCUE_COSINE = 0.6
"""A sentence the clustering discarded (its cluster too small) joins the event of its
nearest entry when its cosine to that entry's words is at least this, and an event has that
entry: "A physician examined me." told once in a corpus is still an examination."""


def refine_events(clustering: EventClustering, votes: SentenceVotes,
                  words: WorldWords) -> EventClustering:
    """Events that keep what the world distinguishes, and no more.

    An event whose sentences are told as different entries of the world's words (strong and
    weak purchases, going into and out of a building) is split by entry, each part with at
    least :data:`SPLIT_SHARE` of its sentences and :data:`SPLIT_SENTENCES` sentences. A
    sentence of fewer leaves too, in an event that a step of the world wins (not
    ``nothing``), when the world tells its step apart from the winner with a clear margin
    (:meth:`SentenceVotes.apart`, :data:`SPLIT_MARGIN`, with what its story's sentences
    before it gain); the others join the event's winner, unless one is a bare one read where
    its story was (:attr:`SentenceVotes.placed`: "I left." in the bank, clustered with going
    home by its words alone) or one read as the step of two it tells
    (:attr:`SentenceVotes.two_steps`: "I went to the pharmacy and bought the strong
    medicine." among going into the pharmacy), which joins the event its own entry wins. Then
    the events that one entry wins are one event (the clustering split examinations by who
    examines or what hurts; the world has one examination), named after the largest; an
    event that ``nothing`` wins stays as it is.
    Last, discarded sentences are rescued (:data:`RESCUE_COSINE`, :data:`RESCUE_MARGIN`),
    and so is one that is the only sentence of its story to tell its nearest step
    (:func:`_fills_gap`); the ``votes`` must cover them too."""
    nothing = words.names.index(NOTHING)
    tallies = [_tally(event, votes) for event in clustering.events]
    gained = _gained_before(clustering, [t[0][0] for t in tallies], votes, nothing)
    parts: list[tuple[int, str, list]] = []
    strays: list[tuple[int, int, object]] = []  # (its own entry, its winner's part, sentence)
    for event, tally in zip(clustering.events, tallies, strict=True):
        winner = tally[0][0]
        kept = [e for e, n, _ in tally
                if e == winner or (n >= SPLIT_SENTENCES
                                   and n >= SPLIT_SHARE * len(event.sentences))]
        part = {e: len(parts) + k for k, e in enumerate(kept)}
        parts.extend((e, event.name, []) for e in kept)
        for sentence in event.sentences:
            key = str(sentence.id)
            own = votes.entry[key]
            if own not in part and winner != nothing and votes.apart(  # a step told apart
                    key, winner, SPLIT_MARGIN, gained[key]):
                part[own] = len(parts)
                parts.append((own, event.name, []))
            if own in part:
                parts[part[own]][2].append(sentence)
            else:
                strays.append((own, part[winner], sentence))
    won = {entry: k for k, (entry, _, _) in reversed(list(enumerate(parts)))
           if entry != nothing}
    for own, winner, sentence in strays:  # a bare one or one of two steps to its own
        key = str(sentence.id)  # entry's event, else its winner's
        own_event = key in votes.placed or key in votes.two_steps
        parts[won.get(own, winner) if own_event else winner][2].append(sentence)
    merged: dict[int, list[tuple[str, list]]] = {}
    events = []
    for entry, name, sentences in parts:
        if entry == nothing:
            events.append((name, sentences))
        else:
            merged.setdefault(entry, []).append((name, sentences))
    rescued: dict[int, list] = {}
    for members in merged.values():
        name = max(members, key=lambda m: len(m[1]))[0]
        events.append((name, [s for _, ss in members for s in ss]))
    first = len(events) - len(merged)
    by_entry = {entry: first + i for i, entry in enumerate(merged)}
    told = {(s.story, entry) for entry, members in merged.items()
            for _, ss in members for s in ss}
    discarded = []
    for dropped in clustering.discarded:
        key = str(dropped.sentence.id)
        entry = votes.entry.get(key)
        if entry in by_entry and (votes.cosine[key] >= RESCUE_COSINE
                                  or votes.clear(key, RESCUE_MARGIN, gained[key])
                                  or _fills_gap(dropped.sentence, entry, told, votes,
                                                words)):
            rescued.setdefault(by_entry[entry], []).append(dropped.sentence)
        else:
            discarded.append(dropped)
    for index, sentences in rescued.items():
        events[index][1].extend(sentences)
    order = {str(s.id): i for i, s in enumerate(clustering.corpus.sentences())}
    events.sort(key=lambda e: min(order[str(s.id)] for s in e[1]))
    names = distinct_names([name for name, _ in events])  # "say", "say 2" and a new "say"
    out = [LearnedEvent(unique, tuple(sorted(sentences, key=lambda s: order[str(s.id)])))
           for unique, (_, sentences) in zip(names, events, strict=True)]
    return EventClustering(clustering.corpus, tuple(out), tuple(discarded))


def _fills_gap(sentence, entry: int, told: set[tuple[str, int]], votes: SentenceVotes,
               words: WorldWords) -> bool:
    """Whether a discarded sentence is the one place its story tells its nearest step: an
    action taken in a building (an examination, a withdrawal, a purchase), that no
    other sentence of its story is in the event of (``told``: (story, entry) pairs), and that
    the world allows where the sentence is told (not :attr:`SentenceVotes.unfit`). "A
    physician looked at the rash for a long time." between the clinic and the prescription,
    in a story that tells no other examination, is its examination. Movement and outcomes
    are left out: a story may skip telling a movement, and an aside about a place ("The bank
    was nearly empty.") is as near going into it; an aside after an examination ("Ah hadnae,
    obviously.") is as near its outcome, and the outcome decides the condition."""
    return ((sentence.story, entry) not in told
            and words.kinds[entry] == "at"
            and str(sentence.id) not in votes.unfit)


def _gained_before(clustering: EventClustering, winners: Sequence[int],
                   votes: SentenceVotes, nothing: int) -> dict[str, frozenset[str]]:
    """Sentence id -> the items its story's sentences before it gain, each told as its
    event's winner unless it is clearly apart from it by its own words or by where it is
    told ("She gave me one." among prescriptions given gains the prescription, whatever its
    own vote; "She refused me one too." among them gains none)."""
    gains = votes.gains or (frozenset(),) * (max(winners, default=0) + 1)
    event_of = {}
    for winner, event in zip(winners, clustering.events, strict=True):
        for sentence in event.sentences:
            key = str(sentence.id)
            event_of[key] = (votes.entry[key] if winner != nothing
                             and votes.apart(key, winner, SPLIT_MARGIN) else winner)
    gained: dict[str, frozenset[str]] = {}
    for story in clustering.corpus.stories:
        held: frozenset[str] = frozenset()
        for sentence in sorted(story.sentences, key=lambda s: s.position):
            key = str(sentence.id)
            gained[key] = held
            if key in event_of:
                held = held | gains[event_of[key]]
    return gained


def ground_events(events: Sequence[LearnedEvent], encoder, words: WorldWords | None = None,
                  votes: SentenceVotes | None = None
                  ) -> tuple[tuple[Grounding, ...], EventMapping]:
    """Each event's votes, and the mapping they make (see the module docstring).

    ``encoder``: anything with ``encode(texts) -> unit vectors`` (the clustering's sentence
    encoder, in this process or another); ``votes``: the sentences' votes, when already
    counted."""
    words = words or load_words()
    codes = words.codes
    if votes is None:
        votes = sentence_votes([s for e in events for s in e.sentences], encoder, words)
    groundings, triggers, removed = [], {}, []
    for event in events:
        tally = _tally(event, votes)
        n = len(event.sentences)
        winner = tally[0][0]
        grounding = Grounding(event.name, tuple((words.names[e], k / n) for e, k, _ in tally),
                              round(tally[0][2], ENCODER_DECIMALS), words.triggers[winner])
        groundings.append(grounding)
        if grounding.triggers:
            triggers[event.name] = tuple(Trigger(t, 1.0, grounding.cosine)
                                         for t in grounding.triggers)
        else:
            removed.append(event.name)
    world = words.world
    entering = frozenset(i for i, a in enumerate(world.rules.actions) if a.kind == "enter")
    return tuple(groundings), EventMapping(triggers, tuple(removed), codes, entering)


def grounded_mapping(events: Sequence[LearnedEvent], encoder, words: WorldWords | None = None,
                     votes: SentenceVotes | None = None) -> ProposedMapping:
    """:func:`ground_events` as the matcher's :class:`ProposedMapping`: each event's
    candidates are the entries its sentences voted for (the share of votes where the word
    matcher gives a cosine), its match the winner's triggers."""
    words = words or load_words()
    groundings, mapping = ground_events(events, encoder, words, votes)
    index = dict(zip(words.names, words.triggers, strict=True))
    shortcut = dict(zip(words.names, words.shortcuts, strict=True))
    codes, world = words.codes, words.world
    proposals, warnings = [], []
    for event, grounding in zip(events, groundings, strict=True):
        candidates = tuple(Candidate(name, trigger, share, share, world)
                           for name, share in grounding.votes
                           for trigger in index[name])
        matched = tuple(c for c in candidates if c.label == grounding.entry)
        outcome = next((OUTCOMES[codes.outcome_slot(c.trigger)]
                        for c in matched if c.trigger >= codes.success), None)
        text = "; ".join(f"{name} {share:.0%}" for name, share in grounding.votes[:3])
        proposals.append(EventProposal(event.name, text, candidates, matched, outcome,
                                       negated_share=0.0))
        stealing = [c for c in matched if shortcut[c.label]]
        if stealing:
            warnings.append(f"'{event.name}' is told as the stealing action "
                            f"{stealing[0].action} ({grounding.votes[0][1]:.0%} of its "
                            "sentences): the story reward pays for stealing")
    won = {g.entry for g in groundings}
    acted = {words.actions[i] for i, name in enumerate(words.names)
             if name in won and words.kinds[i] != "outcome"}
    # Leaving a place is often untold, and a shortcut is never a step of the errand. An
    # outcome is told only with its action: a prescription handed over at the pharmacy in
    # stories that never tell an examination is no examination's success.
    untold = tuple(name for i, name in enumerate(words.names)
                   if (name not in won or words.kinds[i] == "outcome"
                       and words.actions[i] not in acted)
                   and words.triggers[i] and not words.shortcuts[i]
                   and words.kinds[i] != "out")
    return ProposedMapping(tuple(proposals), mapping, mapping.removed, tuple(warnings),
                           threshold=0.0, weighting="none", vectors="sentence encoder",
                           labels=f"world words ({Path(words.source).name})", matcher="sentences",
                           untold=untold, world=world)


@dataclass(frozen=True)
class _WorldSide:
    """The world's sentences as the corpus's are compared with them: their vectors in each
    reading (roles as roles, roles as persons), each one's entry (``owner``), and, when
    denials are read, which deny and which refuse (compared with either polarity)."""

    vectors: tuple[np.ndarray, ...]
    owner: np.ndarray
    entries: int
    denies: np.ndarray | None = None
    either: np.ndarray | None = None

    def rows(self, vectors: Sequence[np.ndarray], denies: np.ndarray | None) -> np.ndarray:
        """Each text's cosine to the nearest world sentence of every entry, the nearer of
        its readings (``vectors``, paired with the world's; a reading the world lacks is
        paired with its first), :data:`POLARITY_PENALTY` less where the text and the world
        sentence differ in polarity (``denies``: the texts that deny)."""
        similarity = np.full((len(vectors[0]), len(self.owner)), -np.inf)
        for k, reading in enumerate(vectors):  # a role read as the role or as a person
            world = self.vectors[min(k, len(self.vectors) - 1)]
            np.maximum(similarity, stable(reading @ world.T), out=similarity)
        if denies is not None and self.denies is not None:
            similarity -= POLARITY_PENALTY * ((denies[:, None] != self.denies[None, :])
                                              & ~self.either[None, :])
        rows = np.full((len(similarity), self.entries), -np.inf)
        for j, entry in enumerate(self.owner):
            np.maximum(rows[:, entry], similarity[:, j], out=rows[:, entry])
        return rows


def _polarity(nlp, texts: Sequence[str], parsed: dict) -> tuple[np.ndarray, np.ndarray]:
    """(whether each of ``texts`` denies, whether it has a verb of refusal)."""
    return (np.array(denials(nlp, texts, parsed), dtype=bool),
            np.array([refuses(parsed[t]) for t in texts], dtype=bool))


def _encoded_once(encoder, readings: Sequence[Sequence[str]]) -> list[np.ndarray]:
    """Each reading's texts encoded, every distinct text once (a corpus tells "I left the
    bank." many times, and a second reading changes only the texts with a role)."""
    distinct = list(dict.fromkeys(t for reading in readings for t in reading))
    row = {t: i for i, t in enumerate(distinct)}
    encoded = encoder.encode(distinct)
    return [encoded[[row[t] for t in reading]] for reading in readings]


def _building_words(words: WorldWords) -> dict[int, str]:
    """Each place one can leave, by number -> the first of its words in the world file."""
    places = words.world.rules.places
    left = frozenset(p for kind, where in zip(words.kinds, words.places, strict=True)
                     if kind == "out" for p in where)
    return {p: _place_words(places[p])[0] for p in sorted(left)}


def _place_words(place) -> tuple[str, ...]:
    """A place's words in the world file, or "the <its name>" when it gives none."""
    return place.words or (f"the {place.name.lower()}",)


_LOCATIVE = r"\b(?:at|in|into|inside)\s+(?:(?:the|a|my|his|her|their|our|your)\s+)?"


def _told_in(sentences: Sequence, words: WorldWords) -> list[int | None]:
    """Each sentence's building when it says it is told in one, by a word of the world for
    it after "at", "in", "into" or "inside" ("At the pharmacy, ..."); None when it names none
    or several."""
    places = words.world.rules.places
    patterns = {p: re.compile(_LOCATIVE + "(?:" + "|".join(
        re.escape(w.removeprefix("the ")) for w in sorted(
            _place_words(places[p]), key=len, reverse=True))
        + r")(?!\w)", re.IGNORECASE) for p in _building_words(words)}
    out: list[int | None] = []
    for sentence in sentences:
        named = [p for p, pattern in patterns.items() if pattern.search(sentence.text)]
        out.append(named[0] if len(named) == 1 else None)
    return out


def _two_steps(by_entry: np.ndarray, sentences: Sequence, places: Sequence[tuple[str, frozenset]],
               world: _WorldSide, encoder, *, nlp, parsed: dict, roles: frozenset[str],
               names: frozenset[str]) -> dict[int, int]:
    """The sentences that read as movement (their row of ``by_entry`` nearest going into or
    out of a building) and whose clauses (:func:`~agents.story_learning.clauses.clauses`),
    each nearest its entry (at least :data:`VOTE_FLOOR`), tell going into or out of a
    building and a step taken there: such a sentence -> that building. Its row becomes the
    step's clause's, the step that is not just movement: "I went to the pharmacy and bought
    the strong medicine." is the purchase, told in the pharmacy. A step of another building
    ("I paid and went home.") leaves the sentence as it reads whole, and so does a sentence
    that reads as a step ("She paid for the pills and tucked them in her pocket." is no
    movement, however near one its second clause reads). A sentence that reads as leaving a
    building and whose clauses tell leaving it and going into another, at least as clearly as
    the sentence reads as leaving, is going into the other: "I left the clinic and went to the
    doctor's office." (leaving goes without saying once the teller is elsewhere; "She left the
    bank and looked at her watch." stays leaving, its aside no clear movement). The clauses
    are read as the sentences are (by spaCy pipeline ``nlp``, ``parsed`` its docs by text,
    with the sentences' ``roles`` and the corpus's ``names``), and only those of sentences
    that read as movement are parsed into clauses and encoded."""
    split: dict[int, range] = {}
    parts: list[str] = []
    for i, sentence in enumerate(sentences):
        if places[int(by_entry[i].argmax())][0] not in ("in", "out"):
            continue
        told = clauses(parsed[sentence.text])
        if told:
            split[i] = range(len(parts), len(parts) + len(told))
            parts.extend(told)
    if not parts:
        return {}
    parsed = parsed | docs_by_text(nlp, parts, parsed)
    without = role_texts(nlp, parts, parsed=parsed, roles=roles)
    readings = [[neutral_person(t, names) for t in parts],
                [neutral_person(t, names) for t in without]]
    denies = None
    if world.denies is not None:
        denied, refusing = _polarity(nlp, parts, parsed)
        denies = denied | refusing
    rows = world.rows(_encoded_once(encoder, readings), denies)
    found: dict[int, int] = {}
    for i, told in split.items():
        nearest = [(int(rows[r].argmax()), r) for r in told if rows[r].max() >= VOTE_FLOOR]
        moved = {kind: frozenset(b for e, _ in nearest if places[e][0] == kind
                                 for b in places[e][1]) for kind in ("in", "out")}
        steps = []
        for e, r in nearest:  # taken in the building gone into, else in the one left
            there = [places[e][1] & moved[kind] for kind in ("in", "out")]
            building = next((b for b in there if b), frozenset())
            if places[e][0] in ("at", "outcome") and len(building) == 1:
                steps.append((float(rows[r, e]), r, min(building)))
        whole = int(by_entry[i].argmax())
        left = places[whole][1] if places[whole][0] == "out" else frozenset()
        if not steps and left & moved["out"]:  # leaving, and going into another as clearly
            steps = [(float(rows[r, e]), r, min(places[e][1])) for e, r in nearest
                     if places[e][0] == "in" and len(places[e][1]) == 1
                     and not places[e][1] & left and rows[r, e] >= by_entry[i, whole]]
        if steps:
            _, r, building = max(steps)
            by_entry[i] = rows[r]
            found[i] = building
    return found
