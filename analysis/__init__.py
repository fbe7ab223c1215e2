"""Analysis: the paper's Tables 1-3 and chi-square tests (and what a careful reviewer asks
next) computed from the study's stored answers, with plots and reports.

Last stage of the pipeline: answers -> tables, tests, figures. In reading order:
``loading`` (answers from an export or the database, validated), ``tables`` (Tables 1-3),
``goodness_of_fit``, ``exact_multinomial``, ``intervals``, ``family_of_tests`` (the family of
six tests), ``order_effect``, ``study_analysis`` (one whole analysis), ``figures``,
``report``, and ``power`` (planning a study). ``paper`` holds the paper's own counts.
"""

from __future__ import annotations

import importlib
from typing import Any

# Each public name -> the submodule that defines it. Submodules import pandas, scipy and
# matplotlib, so they load on first access (PEP 562), not on ``import analysis``: the
# study server imports ``analysis.answers_schema`` and must not pay for them.
_EXPORTS = {
    "EXPORT_VIEW": "loading",
    "ChiSquareResult": "goodness_of_fit",
    "ChoiceTest": "family_of_tests",
    "ChoiceTests": "family_of_tests",
    "OrderEffect": "order_effect",
    "PaperReport": "paper",
    "SampleSize": "power",
    "ShareInterval": "intervals",
    "StudyAnalysis": "study_analysis",
    "analyze_answers": "study_analysis",
    "analyze_paper": "study_analysis",
    "chisquare_uniform": "goodness_of_fit",
    "choice_tests": "family_of_tests",
    "cohens_w": "goodness_of_fit",
    "count_choices": "tables",
    "exact_multinomial_pvalue": "exact_multinomial",
    "goodman_intervals": "intervals",
    "holm_adjust": "family_of_tests",
    "load_answers": "loading",
    "load_answers_from_db": "loading",
    "order_effects": "order_effect",
    "paper_counts": "paper",
    "paper_reported": "paper",
    "participants_needed": "power",
    "plot_shares": "figures",
    "render_report": "report",
    "required_answers": "power",
    "save_figure": "figures",
    "simulated_power": "power",
    "table1": "tables",
    "table2": "tables",
    "table3": "tables",
    "validate_answers": "loading",
    "without_preview": "loading",
    "write_report": "report",
}

__all__ = [
    "EXPORT_VIEW",
    "ChiSquareResult",
    "ChoiceTest",
    "ChoiceTests",
    "OrderEffect",
    "PaperReport",
    "SampleSize",
    "ShareInterval",
    "StudyAnalysis",
    "analyze_answers",
    "analyze_paper",
    "chisquare_uniform",
    "choice_tests",
    "cohens_w",
    "count_choices",
    "exact_multinomial_pvalue",
    "goodman_intervals",
    "holm_adjust",
    "load_answers",
    "load_answers_from_db",
    "order_effects",
    "paper_counts",
    "paper_reported",
    "participants_needed",
    "plot_shares",
    "render_report",
    "required_answers",
    "save_figure",
    "simulated_power",
    "table1",
    "table2",
    "table3",
    "validate_answers",
    "without_preview",
    "write_report",
]


def __getattr__(name: str) -> Any:
    """Import the submodule defining ``name`` on first access and cache the attribute."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
