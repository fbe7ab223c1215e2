"""The persons a story names by their role ("the nurse", "the GP", "a teller"), found by the
grammar of the sentences, and made one as characters' names are.

The sentence encoder puts "The GP examined his ankle." nearer "I went to my GP's office." than
"The doctor examined me.": who does a step is not what step it is, so before sentences are
grounded in the world's (:mod:`agents.story_learning.grounding`), a role is written
``someone`` like a character's name or a pronoun. Which nouns are roles comes from the
sentences, the world's and the corpus's, by two rules of English grammar and no list of
words:

- a common noun that is the subject of a verb whose object is a person (a personal pronoun
  or a character) is a person: "The doctor examined me.", "The teller gave me
  my cash.";
- a common noun that is the subject of a verb whose subject is elsewhere such a person is one
  too: "The GP examined his ankle." beside "A nurse examined her.".

A role is replaced where it is a person in the sentence (a verb's subject or object), not
where it names a place or a thing of its own ("went to the chemist", "the doctor's office"
stay).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from agents.story_learning.parsing import docs_by_text

__all__ = ["PERSON_OBJECTS", "find_roles", "role_texts", "without_roles"]

PERSON_OBJECTS = frozenset({"me", "him", "her", "us", "them", "you", "someone", "somebody"})
"""The object pronouns of English that stand for a person."""

_SUBJECTS = ("nsubj",)
_OBJECTS = ("dobj", "dative", "iobj")
_PERSON_SLOTS = ("nsubj", "nsubjpass", "dobj", "dative", "iobj")
"""Where a role noun stands for the person: a verb's subject or object, not the object of a
preposition ("went to the chemist" is a place) nor a possessive or compound ("the doctor's
office": a thing of theirs)."""


def find_roles(docs: Iterable, characters: frozenset[str] = frozenset()) -> frozenset[str]:
    """The lemmas of the common nouns of spaCy ``docs`` that are persons by the module's two
    rules; ``characters``: the corpus's names, lower case (persons as objects)."""
    docs = list(docs)
    subjects: list[tuple[str, str]] = []  # (verb lemma, subject noun lemma)
    roles: set[str] = set()
    for doc in docs:
        for token in doc:
            if token.dep_ not in _SUBJECTS or not _common_noun(token):
                continue
            verb = token.head
            subjects.append((verb.lemma_.lower(), token.lemma_.lower()))
            if any(_is_person(c, characters) for c in verb.children if c.dep_ in _OBJECTS):
                roles.add(token.lemma_.lower())
    person_verbs = {verb for verb, noun in subjects if noun in roles}
    roles.update(noun for verb, noun in subjects if verb in person_verbs)
    return frozenset(roles)


def without_roles(doc, roles: frozenset[str]) -> str:
    """The text of spaCy ``doc`` with each noun phrase of a role (its determiner, adjectives
    and compounds with it) written ``someone`` where it stands for the person."""
    heads = [t for t in doc if _common_noun(t) and t.lemma_.lower() in roles
             and t.dep_ in _PERSON_SLOTS]
    replaced: dict[int, int] = {}  # first token of a phrase -> one past its last
    for head in heads:
        first = min([head.i, *(c.i for c in head.lefts
                                if c.dep_ in ("det", "amod", "compound", "nummod"))])
        replaced[first] = head.i + 1
    out: list[str] = []
    i = 0
    while i < len(doc):
        if i in replaced:
            end = replaced[i]
            out.append("someone" + doc[end - 1].whitespace_)
            i = end
        else:
            out.append(doc[i].text_with_ws)
            i += 1
    return "".join(out).strip()


def _common_noun(token) -> bool:
    """A common noun, or a proper noun with a determiner ("the GP": a name takes none)."""
    return token.pos_ == "NOUN" or (token.pos_ == "PROPN"
                                    and any(c.dep_ == "det" for c in token.children))


def _is_person(token, characters: frozenset[str]) -> bool:
    if token.pos_ == "PRON":
        return token.lower_ in PERSON_OBJECTS
    return token.pos_ == "PROPN" and token.lower_ in characters


def role_texts(nlp, texts: Sequence[str], characters: frozenset[str] = frozenset(),
               context: Sequence[str] = (), parsed: Mapping[str, object] | None = None,
               roles: frozenset[str] | None = None) -> list[str]:
    """``texts`` with their roles written ``someone``, the roles found in them and in
    ``context`` (the world's sentences) by spaCy pipeline ``nlp``, or ``roles`` when given
    (:func:`find_roles` of other texts: a sentence's clauses take their sentence's roles and
    add none, since "My granddaughter told me to see somebody." alone makes a person of a
    noun that its sentence, "My granddaughter rang and told me to see somebody.", does not).
    Each distinct text is parsed once, and not at all when ``parsed`` (docs ``nlp`` made, by
    text: :attr:`~agents.story_learning.parsing.SpacyParser.docs`) has it: the roles are sets
    of words, which a text told twice adds nothing to."""
    docs = docs_by_text(nlp, [*texts, *(context if roles is None else ())], parsed)
    if roles is None:
        roles = find_roles((docs[t] for t in dict.fromkeys([*texts, *context])), characters)
    rewritten = {t: without_roles(docs[t], roles) for t in dict.fromkeys(texts)}
    return [rewritten[t] for t in texts]
