"""The journey's states and the phase interface: the leaf every layer of the server may read.

A participant's journey runs

    consent -> instructions -> phase 1 -> phase 2 -> ... -> completed

and, from the instructions or any phase, ``ended_early`` (the early completion code); consent
may be ``declined``, and an idle session may be marked ``abandoned``. While a participant is
in a phase, the session's ``state`` is that phase's state, so the state says which phase (and
which page) they are in. This module imports nothing of the server, so storage can count
active sessions, the design can list the phases, and a phase can describe itself, without
any of them loading another layer.

The registry of phases is :data:`PHASES`, one line per phase; :mod:`study_server.phases`
says how to add one.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol

__all__ = [
    "ACTIVE_STATES",
    "JOURNEY_STATES",
    "MAX_BODY_BYTES",
    "PHASES",
    "STATES",
    "Phase",
    "PhaseJourney",
    "Validator",
    "phase_states",
]

PHASES: Mapping[str, str] = MappingProxyType({
    "comparisons": "comparing",
    "writing": "writing",
    "play": "playing",
})
"""Every phase a design may list: ``{its name in the design file: the session state in it}``;
the phase's package is ``study_server.phases.<name>``."""
JOURNEY_STATES = ("consent", "instructions", "completed", "ended_early", "declined", "abandoned")
"""The journey's own states, around the phases."""
STATES = ("consent", "instructions", *PHASES.values(), "completed", "ended_early", "declined",
          "abandoned")
"""Every state a session may be in: consent -> instructions -> each phase of the design (its
state, e.g. comparing) -> completed (or left, or abandoned: idle past the design's
``abandon_after_minutes`` when a slot was needed)."""
ACTIVE_STATES = ("consent", "instructions", *PHASES.values())
"""States of a session that may still change (a participant in one may come back, or be
counted abandoned)."""
MAX_BODY_BYTES = 16 * 1024
"""Largest request body the study accepts (anything larger is a 413): a phase's settings must
let each of its steps fit in one (the server's own limit is far above it)."""

Validator = tuple[Callable[[Any], bool], str]
"""A design field's check and the words for what it expects."""


def phase_states() -> tuple[str, ...]:
    """The session states of every registered phase, in registration order."""
    return tuple(PHASES.values())


class PhaseJourney(Protocol):
    """What a phase's steps may use of the journey (:class:`study_server.services.journey.
    Journey`) they run in."""

    design: Any
    """The study design (:class:`study_server.design.StudyDesign`)."""
    engine: Any
    """The study's database engine."""
    stimuli: Mapping[tuple[str, str], Any]
    """The replays the study shows, by ``(agent, condition)``."""

    def step(self, session_id: str, run: Callable[[Any, Any], Any]) -> Any:
        """A write step ``run(connection, session)``, the session row locked."""

    def read(self, session_id: str, run: Callable[[Any, Any], Any]) -> Any:
        """A read ``run(connection, session)`` on one snapshot."""

    def require_phase(self, session: Any, name: str) -> None:
        """Refuse (409) unless the participant is in the phase ``name``."""

    def touch(self, connection: Any, session_id: str) -> None:
        """Mark the session active now."""

    def keep_active(self, connection: Any, session: Any) -> None:
        """Mark the session active now, unless it was within the last minute."""

    def advance(self, connection: Any, session: Any) -> bool:
        """Leave the current phase: enter the next one, or complete the study."""


@dataclass(frozen=True)
class Phase:
    """What a phase is, declared in its package's ``__init__`` as ``PHASE``.

    The package's other modules are found by name, each by the layer that needs it:
    ``storage`` (its tables, on :data:`study_server.storage.tables.metadata`; read by
    :mod:`study_server.storage.schema`), ``steps`` (``enter`` and ``status``, below; read by
    the journey) and ``routes`` (``BLUEPRINTS``; registered by the application factory).
    """

    name: str
    """Its name in ``[study] phases`` (a key of :data:`PHASES`)."""
    state: str
    """The session state while a participant is in it (the value in :data:`PHASES`)."""
    template: str
    """The page shown in that state (in the package's ``templates/<name>/``)."""
    start_label: str
    """The instructions page's button when this phase comes first ("Start writing")."""
    design_fields: Mapping[str, Mapping[str, Validator]] = field(default_factory=dict)
    """Design sections this phase owns: ``{section: {key: (check, expected)}}``; their
    defaults are in ``default_study.toml``."""
    settings: Callable[[dict[str, Any]], tuple[Any, list[str]]] | None = None
    """``{"section.key": value}`` of its valid fields -> (its settings object, errors
    across fields, each ``"section.key: ..."``); ``StudyDesign.phase_settings[name]``."""
    researcher_links: tuple[tuple[str, str], ...] = ()
    """``(label, endpoint)`` pairs the researcher overview links to."""
    uses_replays: bool = False
    """Whether the study needs the replay folder for this phase."""


# A phase's ``steps`` module defines, run inside the journey's transactions with the session
# row locked:
#   enter(journey: PhaseJourney, connection, session) -> None
#       once, when a participant arrives (the comparisons assign their pairs here);
#   status(journey: PhaseJourney, connection, session) -> dict
#       what the participant may see of the phase, merged into ``Journey.state`` in every
#       state of a design that lists the phase (keys must not clash across phases).
