"""Subcommands of ``quixote`` contributed by the ``analysis`` package.

- ``quixote analyze (--responses FILE | --db URL | --paper) [--out DIR] [--json]
  [--min-watch-seconds S] [--settings FILE]``: the paper's tables and tests from the answers,
  the tests that match the claims, the ranking of every agent and the participant-level
  tests; ``--out`` writes the report, tables and figures; ``--json`` prints the contract of
  SPEC section 9 (plus ``decisive``, ``equivalence`` and ``ranking``); with neither, the
  report is printed. ``--min-watch-seconds`` leaves out answers whose replays did not each
  play that long by the study server's clock.
- ``quixote power``: answers (and participants) per cell from which the power stays above
  the target, exact where cheap, with Holm's correction over the family and the
  probability that every claim holds; conservative shares by default.

Bad input ends the command with one line naming the file, the line and what was expected;
a numeric option out of its range (an option that overrides a setting takes the setting's
range) ends it with one line naming the option, before any work (:mod:`analysis.cli_options`);
statistical warnings are printed as one line each.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Callable

from analysis.cli_options import in_range, one_line_errors
from analysis.numeric_range import NumericRange
from analysis.settings import setting_range

__all__ = ["register"]

MAX_ANSWERS = NumericRange(whole=True, low=3, high=100_000)
"""Sizes per cell ``quixote power --max-answers`` may scan to (a plan starts at 3)."""
COMPLETION = NumericRange(whole=False, low=0.0, high=1.0, low_included=False)
"""Shares of the three conditions a participant may answer, for ``--completion``."""
SECONDS = NumericRange(whole=False, low=0.0)
"""Watch times for ``--min-watch-seconds``."""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's subcommands to the ``quixote`` parser."""
    analyze = subparsers.add_parser(
        "analyze", help="the paper's tables and tests from the study's answers",
        description="Tables 1-3, chi-square tests against uniform (with exact p-values, "
                    "Cohen's w, Goodman intervals, Holm correction), the directional and "
                    "equivalence tests, a Davidson ranking of every agent, and participant-"
                    "level tests, from an answers export, the study database or the paper's "
                    "counts.")
    source = analyze.add_mutually_exclusive_group(required=True)
    source.add_argument("--responses", metavar="FILE", help="answers export (.csv or .json)")
    source.add_argument("--db", metavar="URL",
                        help="study database URL (reads its answers_export view)")
    source.add_argument("--paper", action="store_true", help="the paper's own counts")
    analyze.add_argument("--out", metavar="DIR",
                         help="write report.md, tables (CSV, LaTeX) and figures (PNG, SVG)")
    analyze.add_argument("--json", action="store_true", help="print the results as JSON")
    analyze.add_argument("--min-watch-seconds", type=in_range(SECONDS), metavar="S",
                         help="leave out answers whose two replays did not each play at least "
                              "S seconds by the server's clock (first/second_server_seconds)")
    analyze.add_argument("--settings", metavar="FILE",
                         help="analysis settings (default: analysis/data/analysis.toml)")
    analyze.set_defaults(handler=_with_readable_warnings(run_analyze, "analyze"))
    one_line_errors(analyze)

    power = subparsers.add_parser(
        "power", help="answers and participants needed so that every claim holds",
        description="Per comparison x condition: the smallest number of answers from which "
                    "the power stays above the target (exact enumeration where cheap), at "
                    "level alpha and at Holm's alpha / m, and at the plan's size the "
                    "probability that each claim and every claim holds after Holm.")
    shares = power.add_mutually_exclusive_group()
    shares.add_argument("--shares", metavar="Q,O,B",
                        help="assumed shares of Quixote, other, both answers for one cell")
    shares.add_argument("--paper-shares", action="store_true",
                        help="the paper's observed shares (default: conservative shares, the "
                             "paper's moved towards uniform; see the settings file)")
    power.add_argument("--test", choices=("uniform", "chisquare", "decisive"),
                       default="uniform",
                       help="the claim's test: the test against uniform the report reads "
                            "(exact multinomial below 15 answers, the paper's chi-square from "
                            "15; the default), the chi-square at every size, or the "
                            "directional binomial test among decisive answers")
    power.add_argument("--power", type=in_range(setting_range("target_power")),
                       help="target power, above 0 and below 1 (default 0.8)")
    power.add_argument("--alpha", type=in_range(setting_range("alpha")),
                       help="significance level, above 0 and below 1 (default 0.05)")
    power.add_argument("--simulations", type=in_range(setting_range("simulations")),
                       help="simulated studies where not exact, and for the family (4000)")
    power.add_argument("--seed", type=in_range(setting_range("power_seed")),
                       help="random seed, a whole number from 0 (default 0)")
    power.add_argument("--max-answers", type=in_range(MAX_ANSWERS), default=400,
                       help="largest sample size per cell scanned, 3 to 100000 (default 400)")
    power.add_argument("--completion", type=in_range(COMPLETION), default=1.0,
                       help="share of the three conditions a participant answers, for the "
                            "participant count (default 1; the paper's was 0.8)")
    power.add_argument("--settings", metavar="FILE",
                       help="analysis settings (default: analysis/data/analysis.toml)")
    power.add_argument("--json", action="store_true", help="print the results as JSON")
    power.set_defaults(handler=_with_readable_warnings(run_power, "power"))
    one_line_errors(power)


def _with_readable_warnings(handler: Callable[[argparse.Namespace], int],
                            command: str) -> Callable[[argparse.Namespace], int]:
    """Run ``handler`` and print each warning it raised once, as one plain line."""
    def run(args: argparse.Namespace) -> int:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                return handler(args)
            finally:
                seen = []
                for warning in caught:
                    text = " ".join(str(warning.message).split())
                    if text not in seen:
                        seen.append(text)
                        print(f"quixote {command}: warning: {text}", file=sys.stderr)
    return run


def run_analyze(args: argparse.Namespace) -> int:
    """``quixote analyze``."""
    from analysis.loading import load_answers, load_answers_from_db, watched_at_least
    from analysis.report import render_report, write_report
    from analysis.settings import load_settings
    from analysis.study_analysis import analyze_answers, analyze_paper

    settings = load_settings(args.settings)
    minimum = args.min_watch_seconds
    if args.paper and minimum is not None:
        raise ValueError("--min-watch-seconds needs the study's answers (--responses or "
                         "--db); the paper's counts carry no watch times")
    if args.paper:
        result = analyze_paper(settings=settings)
    else:
        if args.responses:
            answers, source = load_answers(args.responses), args.responses
        else:
            import sqlalchemy as sa

            answers = load_answers_from_db(args.db)  # a bad URL is refused here, named
            source = sa.engine.make_url(args.db).render_as_string(hide_password=True)
        if minimum is not None:
            kept = watched_at_least(answers, minimum)
            source = (f"{source} ({len(answers) - len(kept)} of {len(answers)} answers left "
                      f"out: a replay played under {minimum:g} s by the server's clock)")
            answers = kept
        result = analyze_answers(answers, source=source, settings=settings)
    for comparison, condition in result.tests.left_out:
        print(f"quixote analyze: note: Quixote vs {comparison}, {condition} has no answers and "
              f"leaves the family of tests ({len(result.tests)} remain for Holm's "
              "correction)", file=sys.stderr)
    if args.out:
        paths = write_report(result, args.out)
        if not args.json:
            print("\n".join(str(p) for p in paths))
    if args.json:
        json.dump(result.to_json(), sys.stdout, indent=2)
        print()
    elif not args.out:
        print(render_report(result), end="")
    return 0


_TEST_NAMES = {
    "uniform": "test against uniform the report reads (exact multinomial p-value below 15 "
               "answers, chi-square from 15)",
    "chisquare": "chi-square test against uniform",
    "decisive": "directional test among the decisive answers (exact binomial)",
}


def _parse_shares(text: str) -> tuple[float, float, float]:
    try:
        values = tuple(float(part) for part in text.split(","))
    except ValueError:
        raise ValueError(f"--shares {text!r}: expected three numbers, e.g. 0.6,0.2,0.2") from None
    if len(values) != 3:
        raise ValueError(f"--shares {text!r}: expected three numbers (Quixote, other, both)")
    return values


def run_power(args: argparse.Namespace) -> int:
    """``quixote power``."""
    from analysis.answers_schema import COMPARISONS
    from analysis.paper import paper_counts
    from analysis.power import conservative_shares, paper_shares, plan_study
    from analysis.settings import load_settings

    settings = load_settings(args.settings)
    target = settings.target_power if args.power is None else args.power
    alpha = settings.alpha if args.alpha is None else args.alpha
    simulations = settings.simulations if args.simulations is None else args.simulations
    seed = settings.power_seed if args.seed is None else args.seed
    if args.shares:
        cells = [("assumed", "-", _parse_shares(args.shares))]
        rule = "assumed"
    else:
        shares = paper_shares(paper_counts())
        if args.paper_shares:
            rule = "the paper's observed shares"
        else:
            shares = conservative_shares(shares, settings.shrink_towards_uniform)
            rule = (f"conservative: the paper's shares moved {settings.shrink_towards_uniform:g}"
                    " of the way towards uniform")
        cells = [(row.comparison, row.condition, (row.quixote, row.other, row.both))
                 for row in shares.itertuples(index=False)]
    plan = plan_study(cells, target, alpha, args.test, args.max_answers, settings.exact_up_to,
                      simulations, seed, args.completion,
                      comparisons=len(COMPARISONS) if args.shares else None)
    document = {
        "target_power": target, "alpha": alpha, "test": plan.test, "shares_rule": rule,
        "simulations": simulations, "seed": seed, "completion": args.completion,
        "exact_up_to": settings.exact_up_to, "max_answers": args.max_answers,
        "cells": [{"comparison": c.comparison, "condition": c.condition,
                   "shares": list(c.shares), "answers": c.answers,
                   "answers_holm": c.answers_holm, "power": c.power,
                   "holm_power": c.holm_power} for c in plan.cells],
        "answers_per_cell": plan.answers_per_cell, "participants": plan.participants,
        "every_claim": plan.every_claim,
    }
    if args.json:
        json.dump(document, sys.stdout, indent=2)
        print()
        return 0
    print(f"Power plan for the {_TEST_NAMES[plan.test]}, target power {target} at alpha "
          f"{alpha:g} ({len(plan.cells)} claims; shares: {rule}).")
    print(f"Answers per cell from which the power stays above {target} (exact up to "
          f"{settings.exact_up_to} answers, scanned to {args.max_answers}):")
    for c in plan.cells:
        shares_text = "/".join(f"{s:.2f}" for s in c.shares)
        plain = c.answers if c.answers is not None else f"over {args.max_answers}"
        holm = c.answers_holm if c.answers_holm is not None else f"over {args.max_answers}"
        line = (f"  {c.comparison:>8} {c.condition:>2}  shares {shares_text}: {plain} "
                f"answers (at Holm's alpha/{len(plan.cells)}: {holm})")
        if c.holm_power is not None:
            line += (f"; at the plan's size, power {_probability_text(c.power)}, after Holm "
                     f"{_probability_text(c.holm_power)} (simulated)")
        print(line)
    if plan.answers_per_cell is None:
        print(f"Not every claim reaches power {target} by {args.max_answers} answers per cell.")
        return 0
    print(f"Plan: {plan.answers_per_cell} answers per cell, {plan.participants} participants "
          f"(completion {args.completion:g}); probability that every claim holds after Holm's "
          f"correction: {_probability_text(plan.every_claim)} ({simulations} simulated "
          "studies).")
    return 0


def _probability_text(value: float) -> str:
    """A probability to three decimals that never prints as a certainty it is not."""
    if 0.9995 <= value < 1:
        return "> 0.999"
    if 0 < value < 0.0005:
        return "< 0.001"
    return f"{value:.3f}"
