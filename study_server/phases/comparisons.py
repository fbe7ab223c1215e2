"""The comparisons phase (the paper's study): blind pairwise comparisons of replays.

State ``comparing``. On arrival the pairs are assigned (:mod:`study_server.assignment`);
the participant watches both replays of each pair and answers, one pair after the other;
the last answer ends the phase. Its design fields are the study's own sections
(``[study]`` agents and conditions, ``[question]``, ``[stimulus]``); it stores the tables
``comparisons`` and ``answers``; its page is ``comparison.html`` with ``static/study.js``;
its routes are the participant blueprint's ``/api/comparisons/...``. Its steps are methods
of :class:`~study_server.journey.Journey` (they predate the phases).
"""

from __future__ import annotations

from study_server.phases import Phase

__all__ = ["PHASE"]

PHASE = Phase(
    name="comparisons",
    state="comparing",
    template="comparison.html",
    start_label="Start the first comparison",
    enter=lambda journey, connection, session: journey.assign_comparisons(connection,
                                                                           session),
    status=lambda journey, connection, session: journey.comparison_status(connection,
                                                                           session),
    uses_replays=True,
)
