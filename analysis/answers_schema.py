"""The columns of a study answer: the one place that the study server's export and the
analysis both use.

One row per answer a participant gave to one comparison (a Quixote replay against another
agent's, under one condition). The study server writes these columns to CSV and JSON; the
analysis reads them (and refuses a file that lacks a required column).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

__all__ = [
    "ANSWER_COLUMNS",
    "AnswerColumn",
    "CHOICES",
    "COMPARISONS",
    "COMPARISON_AGENTS",
    "PUBLISHED_AGENT_PATTERN",
    "CONDITIONS",
    "RAW_ANSWERS",
    "REQUIRED_COLUMNS",
    "column_names",
    "comparison_agent_expected",
    "is_comparison_agent",
    "study_comparisons",
]

CONDITIONS = ("C1", "C2", "C3")
"""C1: every examination succeeds; C2: the first fails; C3: every one fails."""
COMPARISONS = ("baseline", "human")
"""The paper's two agents Quixote is compared against (its Tables 2 and 3)."""
COMPARISON_AGENTS = (*COMPARISONS, "locality", "human-played")
"""The agents a study may compare Quixote with: the paper's two, the locality agent, and
the data-driven human (the most common errand sequence of people's plays); and agents
published from the workbench (:data:`PUBLISHED_AGENT_PATTERN`)."""
PUBLISHED_AGENT_PATTERN = re.compile(r"wb-[a-z0-9][a-z0-9-]{0,12}")
"""Names of agents published from the researcher workbench (``wb-<name>``)."""
CHOICES = ("quixote", "other", "both")
"""Which agent the participant found more humanlike (``both``: equally)."""
RAW_ANSWERS = ("first", "second", "both")
"""The button the participant pressed, before un-blinding."""


@dataclass(frozen=True)
class AnswerColumn:
    """One column of the answers table."""

    name: str
    dtype: str
    """``str``, ``int``, ``float``, ``bool`` or ``datetime`` (ISO 8601, UTC)."""
    required: bool
    description: str


ANSWER_COLUMNS: tuple[AnswerColumn, ...] = (
    AnswerColumn("answer_id", "str", True, "unique id of the answer"),
    AnswerColumn("participant", "str", True,
                 "pseudonymised participant id (a keyed hash of PROLIFIC_PID, or of the "
                 "session when there is none); never the raw id"),
    AnswerColumn("session_id", "str", False, "the participant's study session"),
    AnswerColumn("preview", "bool", False,
                 "true for the researcher's preview sessions, which do not count"),
    AnswerColumn("condition", "str", True, "C1, C2 or C3"),
    AnswerColumn("comparison", "str", True, "the other agent: baseline, human, or another comparison agent of the "
                 "study server (locality, human-played, wb-<name>)"),
    AnswerColumn("quixote_position", "int", False,
                 "1 when Quixote's replay was shown first, 2 when second; empty if unknown"),
    AnswerColumn("answer", "str", False, "the button pressed: first, second or both"),
    AnswerColumn("choice", "str", True, "un-blinded answer: quixote, other or both"),
    AnswerColumn("comparison_index", "int", False,
                 "1-3: the comparison's place in the participant's sequence"),
    AnswerColumn("answered_at", "datetime", False, "when the answer was stored"),
    AnswerColumn("first_replay_sha256", "str", False, "hash of the first replay shown"),
    AnswerColumn("second_replay_sha256", "str", False, "hash of the second replay shown"),
    AnswerColumn("first_watch_seconds", "float", False, "time the first replay played"),
    AnswerColumn("second_watch_seconds", "float", False, "time the second replay played"),
    AnswerColumn("first_server_seconds", "float", False,
                 "seconds on the server's clock from when the first replay could start (the "
                 "comparison shown) until its end was reported"),
    AnswerColumn("second_server_seconds", "float", False,
                 "seconds on the server's clock from when the second replay could start (the "
                 "comparison shown; in the sequential layout, the first one's end) until its "
                 "end was reported"),
    AnswerColumn("design_sha256", "str", False, "hash of the study design file"),
    AnswerColumn("consent_version", "str", False, "version of the consent text agreed to"),
    AnswerColumn("assignment", "str", False, "random or balanced"),
    AnswerColumn("stimulus_layout", "str", False, "side_by_side or sequential"),
    AnswerColumn("playback_speed", "float", False, "steps per second of the replays"),
    AnswerColumn("captions", "bool", False, "whether action captions were shown"),
    AnswerColumn("rewatch", "bool", False, "whether a replay could be watched again"),
    AnswerColumn("step_counter", "bool", False,
                 "whether the player showed 'Step n of N' (a replay's length)"),
    AnswerColumn("prolific_attempts", "int", False,
                 "sessions started with the answer's PROLIFIC_PID: 1 as a rule; more when one "
                 "Prolific ID started several (each attempt its own participant; Prolific "
                 "has one submission, whose SESSION_ID the researcher's participants list "
                 "shows beside each attempt); empty without a PROLIFIC_PID"),
)

REQUIRED_COLUMNS = tuple(c.name for c in ANSWER_COLUMNS if c.required)


def is_comparison_agent(name: object) -> bool:
    """Whether ``name`` is a valid comparison agent of the study server.

    Examples
    --------
    >>> is_comparison_agent("locality"), is_comparison_agent("wb-rooms2"), \
    ...     is_comparison_agent("localty")
    (True, True, False)
    """
    return isinstance(name, str) and (name in COMPARISON_AGENTS
                                      or PUBLISHED_AGENT_PATTERN.fullmatch(name) is not None)


def comparison_agent_expected() -> str:
    """What :func:`is_comparison_agent` accepts, for refusal messages."""
    return (", ".join(COMPARISON_AGENTS)
            + " or an agent published from the workbench (wb-<name>)")


def study_comparisons(agents: Iterable[str]) -> tuple[str, ...]:
    """The comparisons of a study whose answers name ``agents``: the paper's two first, in
    their order (always, so that a study of the paper's design keeps its tables), then
    every other agent found, sorted.

    Examples
    --------
    >>> study_comparisons(["wb-rooms", "human", "locality", "human"])
    ('baseline', 'human', 'locality', 'wb-rooms')
    """
    found = {str(agent) for agent in agents}
    return (*COMPARISONS, *sorted(found.difference(COMPARISONS)))


def column_names() -> tuple[str, ...]:
    """Every column, in export order."""
    return tuple(c.name for c in ANSWER_COLUMNS)
