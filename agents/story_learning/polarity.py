"""Whether a sentence denies what it tells ("She would not write him a prescription.", "No
prescription today."), read from its parse.

The sentence encoder barely hears a negation: "He won't prescribe painkillers for a sore
throat, he says." is nearer Pharmacy World's sentences of a prescription given than its
refusals ("The doctor refused to give me a prescription.", ...). Where the
world tells a step and its refusal apart (an examination's success and failure), a sentence
that denies is read against the world's sentences that deny, and one that affirms against
those that affirm (:mod:`agents.story_learning.grounding`). A sentence denies when its parse
has a ``neg`` dependent ("not", "n't", "never"), one of Scots English's negative
auxiliaries (:data:`NEGATIVE_AUXILIARIES`: "wasnae") or one of English's negative
determiners and pronouns (:data:`NEGATIVE_WORDS`: "no prescription", "nothing for the
pain"), outside a clause that describes a noun ("a painkiller that needs no prescription" is
a purchase): grammar, no word of any world. A verb of refusal (:func:`refuses`: "She refuses
to prescribe painkillers.") is told apart too; the grounding reads a corpus sentence with one
as a denial and a world sentence with one against either polarity.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from agents.story_learning.parsing import docs_by_text

__all__ = ["NEGATIVE_AUXILIARIES", "NEGATIVE_WORDS", "NOUN_CLAUSES", "REFUSING_VERBS",
           "denials", "denies", "refuses"]

NEGATIVE_WORDS = frozenset({"no", "none", "nothing", "nobody", "neither", "nor", "never"})
"""The closed class of English's negative determiners, pronouns and adverbs."""

NEGATIVE_AUXILIARIES = frozenset({
    "arenae", "cannae", "couldnae", "didnae", "dinnae", "disnae", "doesnae", "hadnae",
    "hasnae", "havenae", "huvnae", "isnae", "mightnae", "mustnae", "shouldnae", "wasnae",
    "werenae", "widnae", "willnae", "wouldnae", "wullnae"})
"""Scots English's negative auxiliaries, the auxiliary and its "-nae" written as one word
("he wasnae givin her a prescription"): the parser reads no negation in them."""


REFUSING_VERBS = frozenset({"refuse", "decline", "deny"})
"""English's verbs of refusal, by lemma: "She refuses to prescribe painkillers." denies the
prescription, however near the encoder puts it to one given (:func:`refuses`)."""

NOUN_CLAUSES = frozenset({"relcl", "acl"})
"""Dependencies of a clause that describes a noun ("a painkiller that needs no
prescription"): a negation inside one denies the noun's kind, not what the sentence tells."""


def denies(doc) -> bool:
    """Whether spaCy ``doc`` has a negation: a ``neg`` dependent, a negative auxiliary
    (:data:`NEGATIVE_AUXILIARIES`) or a negative word whose parse makes it a determiner,
    pronoun, adverb or conjunction (not "No," as an answer), outside a clause that describes a
    noun (:data:`NOUN_CLAUSES`)."""
    return any((t.dep_ == "neg" or t.lower_ in NEGATIVE_AUXILIARIES
                or (t.lower_ in NEGATIVE_WORDS and t.dep_ != "intj"))
               and not _describes_a_noun(t) for t in doc)


def denials(nlp, texts: Sequence[str], parsed: Mapping[str, object] | None = None
            ) -> list[bool]:
    """:func:`denies` of each of ``texts``, each distinct text parsed once by ``nlp`` unless
    ``parsed`` (docs by text) has it (:func:`~agents.story_learning.parsing.docs_by_text`)."""
    docs = docs_by_text(nlp, texts, parsed)
    return [denies(docs[t]) for t in texts]


def refuses(doc) -> bool:
    """Whether spaCy ``doc`` has a verb of refusal (:data:`REFUSING_VERBS`) outside a clause
    that describes a noun (:data:`NOUN_CLAUSES`)."""
    return any(t.pos_ == "VERB" and t.lemma_.lower() in REFUSING_VERBS
               and not _describes_a_noun(t) for t in doc)


def _describes_a_noun(token) -> bool:
    """Whether ``token`` is inside a clause that describes a noun (:data:`NOUN_CLAUSES`)."""
    return any(a.dep_ in NOUN_CLAUSES for a in [token, *token.ancestors])
