"""Analysis: the paper's Tables 1-3 and chi-square tests (and what a careful reviewer asks
next) computed from the study's stored answers, with plots and reports.

Last stage of the pipeline: answers -> tables, tests, figures. In reading order:
``loading`` (answers from an export or the database, validated), ``tables`` (Tables 1-3),
``goodness_of_fit``, ``exact_multinomial``, ``intervals``, ``family_of_tests`` (the family of
six tests), ``order_effect``, ``study_analysis`` (one whole analysis), ``figures``,
``report``, and ``power`` (planning a study). ``paper`` holds the paper's own counts.
"""

from analysis.exact_multinomial import exact_multinomial_pvalue
from analysis.family_of_tests import ChoiceTest, ChoiceTests, choice_tests, holm_adjust
from analysis.figures import plot_shares, save_figure
from analysis.goodness_of_fit import ChiSquareResult, chisquare_uniform, cohens_w
from analysis.intervals import ShareInterval, goodman_intervals
from analysis.loading import (
    EXPORT_VIEW,
    load_answers,
    load_answers_from_db,
    validate_answers,
    without_preview,
)
from analysis.order_effect import OrderEffect, order_effects
from analysis.paper import PaperReport, paper_counts, paper_reported
from analysis.power import SampleSize, participants_needed, required_answers, simulated_power
from analysis.report import render_report, write_report
from analysis.study_analysis import StudyAnalysis, analyze_answers, analyze_paper
from analysis.tables import count_choices, table1, table2, table3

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
