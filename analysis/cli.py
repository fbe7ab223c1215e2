"""Subcommands of ``quixote`` contributed by the ``analysis`` package.

- ``quixote analyze (--responses FILE | --db URL | --paper) [--out DIR] [--json]
  [--min-watch-seconds S]``: the paper's tables and tests from the answers; ``--out`` writes
  the report, tables and figures; ``--json`` prints the contract of SPEC section 9; with
  neither, the report is printed. ``--min-watch-seconds`` leaves out answers whose replays
  did not each play that long by the study server's clock.
- ``quixote power``: answers (and participants) needed per comparison x condition for a
  given power, by simulation, under the paper's observed shares or ``--shares``.
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's subcommands to the ``quixote`` parser."""
    analyze = subparsers.add_parser(
        "analyze", help="the paper's tables and tests from the study's answers",
        description="Tables 1-3, chi-square tests against uniform (with exact p-values, "
                    "Cohen's w, Goodman intervals, Holm correction) and the order-effect "
                    "check, from an answers export, the study database or the paper's counts.")
    source = analyze.add_mutually_exclusive_group(required=True)
    source.add_argument("--responses", metavar="FILE", help="answers export (.csv or .json)")
    source.add_argument("--db", metavar="URL",
                        help="study database URL (reads its answers_export view)")
    source.add_argument("--paper", action="store_true", help="the paper's own counts")
    analyze.add_argument("--out", metavar="DIR",
                         help="write report.md, tables (CSV, LaTeX) and figures (PNG, SVG)")
    analyze.add_argument("--json", action="store_true", help="print the results as JSON")
    analyze.add_argument("--min-watch-seconds", type=float, metavar="S",
                         help="leave out answers whose two replays did not each play at least "
                              "S seconds by the server's clock (first/second_server_seconds)")
    analyze.set_defaults(handler=run_analyze)

    power = subparsers.add_parser(
        "power", help="answers and participants needed for a given power, by simulation",
        description="Simulate the study's chi-square test to find how many answers per "
                    "comparison x condition reach the target power.")
    power.add_argument("--shares", metavar="Q,O,B",
                       help="assumed shares of Quixote, other, both answers (default: the "
                            "paper's observed shares, per comparison and condition)")
    power.add_argument("--power", type=float, default=0.8, help="target power (default 0.8)")
    power.add_argument("--alpha", type=float, default=0.05,
                       help="significance level (default 0.05)")
    power.add_argument("--simulations", type=int, default=2000,
                       help="simulated studies per sample size (default 2000)")
    power.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    power.add_argument("--max-answers", type=int, default=500,
                       help="largest sample size per cell tried (default 500)")
    power.add_argument("--completion", type=float, default=1.0,
                       help="share of the three conditions a participant answers, for the "
                            "participant count (default 1; the paper's was 0.8)")
    power.add_argument("--json", action="store_true", help="print the results as JSON")
    power.set_defaults(handler=run_power)


def run_analyze(args: argparse.Namespace) -> int:
    """``quixote analyze``."""
    from analysis.loading import load_answers, load_answers_from_db, watched_at_least
    from analysis.report import render_report, write_report
    from analysis.study_analysis import analyze_answers, analyze_paper

    minimum = args.min_watch_seconds
    if args.paper and minimum is not None:
        raise ValueError("--min-watch-seconds needs the study's answers (--responses or "
                         "--db); the paper's counts carry no watch times")
    if args.paper:
        result = analyze_paper()
    else:
        if args.responses:
            answers, source = load_answers(args.responses), args.responses
        else:
            import sqlalchemy as sa

            source = sa.engine.make_url(args.db).render_as_string(hide_password=True)
            answers = load_answers_from_db(args.db)
        if minimum is not None:
            kept = watched_at_least(answers, minimum)
            source = (f"{source} ({len(answers) - len(kept)} of {len(answers)} answers left "
                      f"out: a replay played under {minimum:g} s by the server's clock)")
            answers = kept
        result = analyze_answers(answers, source=source)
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
    from analysis.paper import paper_counts
    from analysis.power import paper_shares, participants_needed, required_answers

    if args.shares:
        cells = [("assumed", "-", _parse_shares(args.shares))]
    else:
        shares = paper_shares(paper_counts())
        cells = [(row.comparison, row.condition, (row.quixote, row.other, row.both))
                 for row in shares.itertuples(index=False)]
    results = []
    for comparison, condition, cell_shares in cells:
        result = required_answers(cell_shares, args.power, args.alpha, args.simulations,
                                  args.seed, max_n=args.max_answers, progress=True)
        results.append({"comparison": comparison, "condition": condition,
                        "shares": list(result.shares), "answers": result.answers,
                        "power": result.power})
    reached = [r["answers"] for r in results if r["answers"] is not None]
    participants = (participants_needed(max(reached), args.completion)
                    if len(reached) == len(results) else None)
    document = {"target_power": args.power, "alpha": args.alpha,
                "simulations": args.simulations, "seed": args.seed,
                "completion": args.completion, "cells": results,
                "participants": participants}
    if args.json:
        json.dump(document, sys.stdout, indent=2)
        print()
        return 0
    print(f"Answers per cell for power {args.power:g} at alpha {args.alpha:g} "
          f"({args.simulations} simulations per size, seed {args.seed}):")
    for r in results:
        shares_text = "/".join(f"{s:.2f}" for s in r["shares"])
        found = (f"{r['answers']} answers (power {r['power']:.3f})" if r["answers"]
                 else f"not reached by {args.max_answers} answers")
        print(f"  {r['comparison']:>8} {r['condition']:>2}  shares {shares_text}: {found}")
    if participants is not None:
        print(f"Participants needed for every cell (completion {args.completion:g}): "
              f"{participants}")
    return 0
