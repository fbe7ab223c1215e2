"""The clauses of a sentence that tells several steps, read from its parse.

Writers join steps with "and": "I went to the pharmacy and bought the strong medicine.",
"He goes to bank first and takes out money with his card.". The sentence encoder hears the
whole sentence as near going into the building as buying there, and a sentence is one step of
the story. Its clauses, each read alone, say which steps it tells, so that the grounding can
read it as the step that is not just movement, or as going into a building when it also tells
leaving another ("I left the clinic and went to the doctor's office.";
:mod:`agents.story_learning.grounding`).

A clause is a verb of the chain of verbs coordinated with the sentence's root (``conj``
dependents: "left the clinic, went to the bank and took out forty dollars" has three), with
its own words and not those of the verbs coordinated with it; a clause with no subject of its
own takes the first clause's ("bought the strong medicine" is "I bought the strong
medicine."). Grammar only: no word of any world.
"""

from __future__ import annotations

__all__ = ["CLAUSE_VERBS", "SUBJECTS", "clauses"]

CLAUSE_VERBS = frozenset({"VERB", "AUX"})
"""The parts of speech of a clause's head."""

SUBJECTS = frozenset({"nsubj", "nsubjpass", "expl"})
"""The dependencies of a clause's subject."""


def clauses(doc) -> tuple[str, ...]:
    """The clauses of spaCy ``doc``, each as a sentence of its own ("I bought the strong
    medicine."), in the order written; none when its root has no verb coordinated with it."""
    roots = [t for t in doc if t.dep_ == "ROOT"]
    if len(roots) != 1 or roots[0].pos_ not in CLAUSE_VERBS:
        return ()
    heads = [roots[0]]
    for head in heads:  # the chain: a coordinated verb's own coordinated verbs too
        heads.extend(t for t in head.children if t.dep_ == "conj" and t.pos_ in CLAUSE_VERBS)
    if len(heads) < 2:
        return ()
    subject = next((_words(c) for h in heads for c in h.children if c.dep_ in SUBJECTS), "")
    out = []
    for head in heads:
        others = {t.i for c in head.children if c in heads for t in c.subtree}
        words = [t for t in head.subtree if t.i not in others
                 and not (t.head == head and t.dep_ in ("cc", "punct"))]
        text = "".join(t.text_with_ws for t in words).strip()
        if subject and not any(c.dep_ in SUBJECTS for c in head.children):
            text = f"{subject} {text}" if text else text
        text = text.rstrip(" ,;:")
        out.append(f"{text[:1].upper()}{text[1:]}.")
    return tuple(out)


def _words(token) -> str:
    """The words of ``token``'s subtree, as written."""
    return "".join(t.text_with_ws for t in token.subtree).strip()
