"""The stored answers as the analysis package reads them, and the researcher's live Table 1
counted by that package: the overview page and ``quixote analyze``'s report count alike
(:func:`analysis.tables.count_choices`, :func:`analysis.tables.table1`), preview answers
left out."""

from __future__ import annotations

from typing import Any

import pandas as pd
from sqlalchemy import Connection

from analysis.answers_schema import column_names
from analysis.loading import validate_answers
from analysis.tables import count_choices, table1
from study_server.phases.comparisons.storage import answer_rows

__all__ = ["answers_frame", "live_table1"]


def answers_frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """The export's rows (:func:`.storage.answer_rows`) as validated answers."""
    return validate_answers(pd.DataFrame(rows, columns=list(column_names())))


def live_table1(connection: Connection, comparison_agents: tuple[str, ...],
                conditions: tuple[str, ...]) -> dict[str, Any]:
    """The paper's Table 1, live: answers per comparison agent x condition (no previews),
    ``{"conditions": [...], "counts": {agent: {condition: n}}}``: every agent and condition
    of the design, and any other with answers."""
    counts = {agent: dict.fromkeys(conditions, 0) for agent in comparison_agents}
    rows = answer_rows(connection)
    if rows:
        tidy = table1(count_choices(answers_frame(rows)))
        for row in tidy.itertuples(index=False):
            known = row.condition in counts.get(row.comparison, {})
            if row.responses or known:
                counts.setdefault(row.comparison, {})[row.condition] = int(row.responses)
    return {"conditions": list(conditions), "counts": counts}
