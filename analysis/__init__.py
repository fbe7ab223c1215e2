"""Analysis: the paper's Tables 1-3 and chi-square tests (and what a careful reviewer asks
next) computed from the study's stored answers, with plots and reports.

Last stage of the pipeline: answers -> tables, tests, figures. In reading order:
``settings`` (the researcher's choices, ``data/analysis.toml``), ``loading`` (answers from
an export or the database, validated), ``tables`` (Tables 1-3), ``goodness_of_fit``,
``exact_multinomial``, ``uniform_pvalue`` (which of the two the report reads),
``intervals``, ``directional`` (the tests that match the claims), ``family_of_tests``
(the family of six tests), ``order_effect``, ``participant_tests`` (participants as the
unit), ``ranking`` (a Davidson ranking of every agent),
``study_analysis`` (one whole analysis), ``figures``, ``report``, and ``power`` (planning a
study). ``paper`` holds the paper's own counts.
"""

from __future__ import annotations

import importlib
from typing import Any

# Each public name -> the submodule that defines it. Submodules import pandas, scipy and
# matplotlib, so they load on first access (PEP 562), not on ``import analysis``: the
# study server imports ``analysis.answers_schema`` and must not pay for them.
_EXPORTS = {
    "AgentStrength": "ranking",
    "AnalysisSettings": "settings",
    "CellPlan": "power",
    "ChiSquareResult": "goodness_of_fit",
    "ChoiceTest": "family_of_tests",
    "ChoiceTests": "family_of_tests",
    "DavidsonFit": "ranking",
    "DecisiveTest": "directional",
    "EXPORT_VIEW": "loading",
    "EquivalenceTest": "directional",
    "OrderEffect": "order_effect",
    "PaperReport": "paper",
    "ParticipantTest": "participant_tests",
    "Ranking": "ranking",
    "SampleSize": "power",
    "ShareInterval": "intervals",
    "StudyAnalysis": "study_analysis",
    "StudyPlan": "power",
    "analyze_answers": "study_analysis",
    "analyze_paper": "study_analysis",
    "cell_power": "power",
    "chisquare_uniform": "goodness_of_fit",
    "choice_tests": "family_of_tests",
    "cohens_w": "goodness_of_fit",
    "conservative_shares": "power",
    "count_choices": "tables",
    "decisive_test": "directional",
    "equivalence_test": "directional",
    "exact_multinomial_pvalue": "exact_multinomial",
    "fit_davidson": "ranking",
    "goodman_intervals": "intervals",
    "holm_adjust": "family_of_tests",
    "holm_adjusted": "family_of_tests",
    "load_answers": "loading",
    "load_answers_from_db": "loading",
    "load_settings": "settings",
    "order_effects": "order_effect",
    "pairwise_outcomes": "ranking",
    "paper_counts": "paper",
    "paper_reported": "paper",
    "participant_order_effect": "participant_tests",
    "participant_preference": "participant_tests",
    "participants_needed": "power",
    "plan_study": "power",
    "plot_ranking": "figures",
    "plot_shares": "figures",
    "rank_agents": "ranking",
    "read_uniform_pvalues": "uniform_pvalue",
    "render_report": "report",
    "required_answers": "power",
    "save_figure": "figures",
    "sign_flip_pvalue": "participant_tests",
    "simulated_power": "power",
    "table1": "tables",
    "table2": "tables",
    "table3": "tables",
    "uniform_test_of": "uniform_pvalue",
    "validate_answers": "loading",
    "without_preview": "loading",
    "write_report": "report",
}

__all__ = [
    "AgentStrength",
    "AnalysisSettings",
    "CellPlan",
    "ChiSquareResult",
    "ChoiceTest",
    "ChoiceTests",
    "DavidsonFit",
    "DecisiveTest",
    "EXPORT_VIEW",
    "EquivalenceTest",
    "OrderEffect",
    "PaperReport",
    "ParticipantTest",
    "Ranking",
    "SampleSize",
    "ShareInterval",
    "StudyAnalysis",
    "StudyPlan",
    "analyze_answers",
    "analyze_paper",
    "cell_power",
    "chisquare_uniform",
    "choice_tests",
    "cohens_w",
    "conservative_shares",
    "count_choices",
    "decisive_test",
    "equivalence_test",
    "exact_multinomial_pvalue",
    "fit_davidson",
    "goodman_intervals",
    "holm_adjust",
    "holm_adjusted",
    "load_answers",
    "load_answers_from_db",
    "load_settings",
    "order_effects",
    "pairwise_outcomes",
    "paper_counts",
    "paper_reported",
    "participant_order_effect",
    "participant_preference",
    "participants_needed",
    "plan_study",
    "plot_ranking",
    "plot_shares",
    "rank_agents",
    "read_uniform_pvalues",
    "render_report",
    "required_answers",
    "save_figure",
    "sign_flip_pvalue",
    "simulated_power",
    "table1",
    "table2",
    "table3",
    "uniform_test_of",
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
