"""The examples in the analysis package's docstrings run and print what they claim."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["directional", "exact_multinomial", "family_of_tests", "figures", "goodness_of_fit",
           "intervals", "participant_tests", "ranking", "settings",
           "loading", "order_effect", "paper", "power", "report", "study_analysis", "tables",
           "uniform_pvalue", "numeric_range", "cli_options"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(f"analysis.{name}")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
    assert result.attempted > 0
