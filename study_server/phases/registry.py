"""The registered phases' descriptions (:class:`~study_server.journey_states.Phase`), each
read from its package's ``__init__`` on first use (which imports nothing but the leaf and the
phase's own rules)."""

from __future__ import annotations

from functools import cache
from importlib import import_module

from study_server.journey_states import PHASES, Phase

__all__ = ["load_phase"]


@cache
def load_phase(name: str) -> Phase:
    """The registered phase ``name``."""
    if name not in PHASES:
        raise ValueError(f"phase {name!r} is not registered; expected one of "
                         + ", ".join(repr(p) for p in PHASES))
    phase = import_module(f"study_server.phases.{name}").PHASE
    if (phase.name, phase.state) != (name, PHASES[name]):
        raise ValueError(f"phase module {name!r} defines name {phase.name!r} and state "
                         f"{phase.state!r}; expected {name!r} and {PHASES[name]!r}")
    return phase
