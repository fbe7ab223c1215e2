"""Every numeric option of ``quixote analyze`` and ``quixote power`` is range-checked before
any work: a bad value ends the command with one line naming the option, exit status 2."""

from __future__ import annotations

import pytest

from analysis import power
from analysis.numeric_range import NumericRange
from analysis.settings import setting_range
from quixote.cli import main

POWER = ["power", "--shares", "0.8,0.1,0.1", "--max-answers", "20"]


def refused(argv, capsys) -> str:
    """The one line the command prints for ``argv``; it must exit 2 and print nothing else."""
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and captured.out == "" and "Traceback" not in captured.err
    return lines[0]


@pytest.mark.parametrize(("option", "value", "expected"), [
    ("--simulations", "0", "'0': expected a whole number at least 1 and at most 10000000"),
    ("--simulations", "-3", "'-3': expected a whole number at least 1"),
    ("--simulations", "2.5", "'2.5' is not a whole number; expected a whole number at least 1"),
    ("--power", "1", "'1': expected above 0.0 and below 1.0"),
    ("--power", "nan", "'nan': expected above 0.0 and below 1.0"),
    ("--alpha", "0", "'0': expected above 0.0 and below 1.0"),
    ("--alpha", "five", "'five' is not a number; expected above 0.0 and below 1.0"),
    ("--seed", "-1", "'-1': expected a whole number at least 0"),
    ("--max-answers", "2", "'2': expected a whole number at least 3 and at most 100000"),
    ("--completion", "0", "'0': expected above 0.0 and at most 1.0"),
    ("--completion", "1.2", "'1.2': expected above 0.0 and at most 1.0"),
])
def test_a_bad_power_option_is_one_line(capsys, option, value, expected):
    line = refused([*POWER, option, value], capsys)
    assert line.startswith(f"quixote power: error: argument {option}: {expected}")


@pytest.mark.parametrize("value", ["-1", "inf", "soon"])
def test_a_bad_watch_time_is_one_line(capsys, value):
    line = refused(["analyze", "--paper", "--min-watch-seconds", value], capsys)
    assert line.startswith(f"quixote analyze: error: argument --min-watch-seconds: '{value}'")
    assert line.endswith("expected at least 0.0")


def test_the_options_take_the_settings_ranges():
    for field in ("target_power", "alpha", "simulations", "power_seed"):
        assert isinstance(setting_range(field), NumericRange)
    assert 10_000_000 in setting_range("simulations")
    assert 10_000_001 not in setting_range("simulations") and 0.0 not in setting_range("alpha")


def test_good_options_still_run(capsys):
    assert main([*POWER, "--simulations", "200", "--power", "0.7", "--alpha", "0.1",
                 "--seed", "4", "--completion", "0.8"]) == 0
    out = capsys.readouterr().out
    assert "target power 0.7 at alpha 0.1" in out and "(200 simulated studies)" in out


@pytest.mark.parametrize("call", [
    lambda: power.plan_study([("a", "-", (0.8, 0.1, 0.1))], max_n=10, simulations=0),
    lambda: power.cell_power((0.8, 0.1, 0.1), 10, simulations=-3),
    lambda: power.required_answers((0.8, 0.1, 0.1), max_n=10, simulations=0),
])
def test_the_planning_functions_refuse_a_count_of_simulations_below_one(call):
    with pytest.raises(ValueError, match="simulations must be a positive whole number, got"):
        call()


def test_the_schema_s_ranges_are_those_the_settings_module_wrote_before():
    """Each setting's range as analysis/settings.py listed it before the schema held them."""
    whole = {"bootstrap": (1, 1_000_000), "ranking_seed": (0, 2**63 - 1),
             "permutations": (1, 10_000_000), "permutation_seed": (0, 2**63 - 1),
             "exact_up_to": (1, 2000), "simulations": (1, 10_000_000),
             "power_seed": (0, 2**63 - 1)}
    real = {"equivalence_margin": (0.0, 0.5, False), "confidence": (0.0, 1.0, False),
            "target_power": (0.0, 1.0, False), "alpha": (0.0, 1.0, False),
            "shrink_towards_uniform": (0.0, 1.0, True)}
    for field, (low, high) in whole.items():
        assert setting_range(field) == NumericRange(whole=True, low=low, high=high)
    for field, (low, high, included) in real.items():
        assert setting_range(field) == NumericRange(whole=False, low=low, high=high,
                                                    low_included=included,
                                                    high_included=included)
