"""The comparisons phase (the paper's study): blind pairwise comparisons of replays.

State ``comparing``. On arrival the pairs are assigned (:mod:`.assignment`; idle sessions
first marked abandoned, :mod:`.expiry`); the participant watches both replays of each pair
(:mod:`.stimuli`, redacted; their ends checked on the server's clock, :mod:`.playback`) and
answers, one pair after the other; the last answer ends the phase (:mod:`.steps`). Its design
fields are the study's own sections (``[study]`` agents and conditions, ``[question]``,
``[stimulus]``: :mod:`study_server.design`); it stores the tables ``comparisons`` and
``answers`` and defines the view ``answers_export`` (:mod:`.storage`); its page is
``comparisons/page.html`` with ``static/study.js``; its routes are ``/api/comparisons/...``
(:mod:`.routes`).
"""

from __future__ import annotations

from study_server.journey_states import Phase

__all__ = ["PHASE"]

PHASE = Phase(
    name="comparisons",
    state="comparing",
    template="comparisons/page.html",
    start_label="Start the first comparison",
    uses_replays=True,
)
