"""Analysis: the paper's Tables 1-3 and chi-square tests (and what a careful reviewer asks
next) computed from the study's stored answers, with plots and reports.

Last stage of the pipeline: answers -> tables, tests, figures.
"""
