"""The phases of a study: what a participant does between the instructions and the end.

A study design lists its phases in order (``[study] phases = ["comparisons"]``, the paper's
design, is the default). The journey (:mod:`study_server.journey`) runs

    consent -> instructions -> phase 1 -> phase 2 -> ... -> completed

and, from the instructions or any phase, ``ended_early`` (the early completion code), so
that resume on reload, leaving early, preview mode and the completion codes cover every
phase without the phase doing anything for them. While a participant is in a phase, the
session's ``state`` is that phase's state name; since a design lists a phase at most once,
the state says which phase (and so which page) the participant is in.

How to add a phase
------------------
1. Write ``study_server/phases/<name>.py`` defining ``PHASE = Phase(...)`` (see
   :class:`Phase`; :mod:`study_server.phases.writing` is a full example with its own
   design section, table, routes, page and researcher export).
2. Register it with one line in :data:`PHASES` below: ``"<name>": "<state>"``, the phase's
   name in the design file and the session state while a participant is in it (at most
   16 characters, not one of the journey's own states). The name becomes valid in
   ``[study] phases``; the state counts as active (a participant in it may come back or be
   abandoned) wherever sessions are counted.
3. What it stores goes in new tables in :mod:`study_server.schema`, with a migration in
   :data:`study_server.db.MIGRATIONS` that adds them (``table.create(connection,
   checkfirst=True)``: a migration must not depend on which version came before it).
4. Its page is a template in ``study_server/templates`` that extends ``base.html`` and
   includes ``leave.html``; its script lives in ``study_server/static``.

A phase's own steps are functions ``(connection, session)`` run through
:meth:`Journey.step <study_server.journey.Journey.step>` (writes: the session row locked,
committed before the result is returned, possibly in another thread, so take what you need
from the request and ``flask.g`` first) or :meth:`Journey.read
<study_server.journey.Journey.read>`; a step
checks the participant is in its phase with ``journey.require_phase(session, name)``, marks
activity with ``journey.touch``, and when it finishes the phase calls
:meth:`Journey.advance <study_server.journey.Journey.advance>` inside the same transaction,
which enters the next phase (its ``enter``) or completes the study.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import import_module
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from flask import Blueprint
    from sqlalchemy import Connection, Row

    from study_server.journey import Journey

__all__ = ["JOURNEY_STATES", "PHASES", "Phase", "load_phase", "phase_states"]

PHASES: Mapping[str, str] = MappingProxyType({
    "comparisons": "comparing",
    "writing": "writing",
    "play": "playing",
})
"""Every phase a design may list: ``{name in the design file: session state in it}``."""
JOURNEY_STATES = ("consent", "instructions", "completed", "ended_early", "declined", "abandoned")
"""The journey's own states, around the phases."""

Validator = tuple[Callable[[Any], bool], str]
"""A design field's check and the words for what it expects."""


@dataclass(frozen=True)
class Phase:
    """One phase of a study: its states, its design section, its steps and its pages."""

    name: str
    """Its name in ``[study] phases`` (a key of :data:`PHASES`)."""
    state: str
    """The session state while a participant is in it (the value in :data:`PHASES`)."""
    template: str
    """The page shown in that state."""
    start_label: str
    """The instructions page's button when this phase comes first ("Start writing")."""
    enter: Callable[[Journey, Connection, Row], None]
    """Called once when a participant arrives, in the arriving step's transaction, with
    the session row locked (the comparisons assign their pairs here)."""
    status: Callable[[Journey, Connection, Row], dict[str, Any]]
    """What the participant may see of this phase, merged into ``Journey.state``; called
    in every state of a design that lists the phase (keys must not clash across phases)."""
    design_fields: Mapping[str, Mapping[str, Validator]] = field(default_factory=dict)
    """Design sections this phase owns: ``{section: {key: (check, expected)}}``; their
    defaults are in ``default_study.toml``."""
    settings: Callable[[dict[str, Any]], tuple[Any, list[str]]] | None = None
    """``{"section.key": value}`` of its valid fields -> (its settings object, errors
    across fields, each ``"section.key: ..."``); ``StudyDesign.phase_settings[name]``."""
    blueprints: tuple[Blueprint, ...] = ()
    """Its routes (participant JSON and researcher pages), registered when a design
    lists the phase."""
    researcher_links: tuple[tuple[str, str], ...] = ()
    """``(label, endpoint)`` pairs the researcher overview links to."""
    uses_replays: bool = False
    """Whether the study needs the replay folder for this phase."""


def phase_states() -> tuple[str, ...]:
    """The session states of every registered phase, in registration order."""
    return tuple(PHASES.values())


def load_phase(name: str) -> Phase:
    """The registered phase ``name`` (its module is imported on first use)."""
    if name not in PHASES:
        raise ValueError(f"phase {name!r} is not registered; expected one of "
                         + ", ".join(repr(p) for p in PHASES))
    phase = import_module(f"{__name__}.{name}").PHASE
    if (phase.name, phase.state) != (name, PHASES[name]):
        raise ValueError(f"phase module {name!r} defines name {phase.name!r} and state "
                         f"{phase.state!r}; expected {name!r} and {PHASES[name]!r}")
    return phase
