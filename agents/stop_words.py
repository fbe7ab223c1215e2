"""The words that say nothing of an event, in one place, for the three readers that drop them.

Each list has its job, and they differ on purpose:

- :data:`MATCHER_STOP_WORDS`: dropped before word vectors are averaged (the ambiguous-events
  experiment and the word-vector matcher). Deliberately short: a stock list would drop "not"
  (turning Not Receive Prescription into Receive Prescription) and "up" (Pick up into Pick).
- :data:`LIGHT_WORDS`: the matcher's words and the light verbs ("get examined" says
  "examine", "go to the bank" says "bank"), dropped from both an event's words and an action's
  label before they are compared; "not" and "up" stay.
- :data:`EVENT_STOP_WORDS`: dropped from a parsed sentence's lemmas when the story learner names
  an event. It drops "not" and "up" too: the parse keeps negation and particles apart (a
  negated verb, "pick up" as one verb), so the bare words say nothing more.
"""

from __future__ import annotations

__all__ = ["EVENT_STOP_WORDS", "LIGHT_WORDS", "MATCHER_STOP_WORDS"]

MATCHER_STOP_WORDS = frozenset({"to", "at", "the", "a", "an", "of", "in"})
"""Words dropped before averaging word vectors."""

LIGHT_WORDS = MATCHER_STOP_WORDS | {"go", "get", "come", "do", "have", "be", "make", "s"}
"""Words dropped from both sides of a word-vector match: :data:`MATCHER_STOP_WORDS`, the light
verbs and the possessive's "s"."""

EVENT_STOP_WORDS = MATCHER_STOP_WORDS | {
    "and", "or", "but", "if", "then", "so", "as", "by", "for", "with", "from", "into", "onto",
    "on", "off", "out", "up", "down", "over", "under", "about", "after", "before", "again",
    "also", "just", "very", "really", "quickly", "slowly", "there", "here", "this", "that",
    "these", "those", "it", "its", "it's", "is", "was", "were", "be", "been", "being", "am",
    "are", "do", "did", "does", "done", "have", "has", "had", "having", "he", "she", "him",
    "her", "his", "hers", "they", "them", "their", "we", "us", "our", "i", "me", "my", "you",
    "your", "who", "whom", "which", "what", "when", "where", "while", "not", "no", "all",
    "some", "any", "each", "every", "one", "himself", "herself", "themselves", "myself",
    "finally", "first", "next", "later", "soon", "still", "too", "would", "could", "should",
    "will", "can", "may", "might", "must"}
"""Words that say nothing of the event in a parsed sentence (the story learner's naming and
features)."""
