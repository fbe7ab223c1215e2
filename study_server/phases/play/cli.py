"""``quixote humans``: people's plays as replays, and how close each agent comes to them.

``quixote humans --db URL --out DIR`` writes every finished play of a study database as a
replay (``person-<id>-<condition>.json``), ``plays.json``, and ``summary.json`` (per
condition: errand sequences and their counts, how many stole, gave up or wandered), and
prints the summary. A play with a step sooner than a person acts (the design's
``play.min_step_seconds``, ``--config FILE``, default the shipped design's) is exported
marked ``too_fast`` in ``plays.json``, and left out of the summary, the comparisons and the
``human-played`` agent, saying so in one line, unless ``--include-too-fast``. A database
that does not exist or holds no plays table is one line naming it (exit 2), and nothing is
made, neither the database nor ``DIR``.
``--compare POLICY...`` then measures each policy against the plays
(:mod:`analysis.believability`), prints the table (``--json``: as JSON) and draws
``believability.png`` into ``DIR``; the plays may also come from an exported folder
(``--plays DIR``). A POLICY is a policy directory (``quixote train``) or an agent's name:
``quixote`` and ``baseline`` (trained, or reused from ``--cache``), ``human`` (the scripted
one) and ``human-played`` (the most common errand sequence of these very plays); a name
wins over a directory of that name (write ``./quixote`` for the directory).

The plays are of the design's world (``study.world`` of ``--config``; ``--world FILE``
names it otherwise, default Pharmacy World); another world than Pharmacy World brings its
own stories and mapping (``--stories FILE --mapping FILE``), which give the replays' story
events and rewards. Plays of another world than the one named are refused in one line.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from analysis.cli_options import one_line_errors
from study_server.cli_ranges import COUNT, EPISODES, SEED

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``humans`` to the ``quixote`` parser."""
    parser = subparsers.add_parser(
        "humans", help="export people's plays as replays; measure agents against them",
        description="Export every finished play of a study database as a replay with a "
                    "summary per condition; with --compare, measure each policy's errand "
                    "sequences against the plays (share identical, mean normalised edit "
                    "distance, bootstrap intervals over players) and draw the figure.",
    )
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--db", metavar="URL", help="the study's SQLAlchemy database URL")
    source.add_argument("--plays", metavar="DIR", help="a folder written by --db ... --out")
    parser.add_argument("--out", metavar="DIR", help="where to write the replays, plays.json, "
                        "summary.json and believability.png (required with --db)")
    parser.add_argument("--include-preview", action="store_true",
                        help="also export the researcher's preview plays")
    parser.add_argument("--config", metavar="FILE", help="the study design the plays were "
                        "made under (default: shipped): its play.min_step_seconds is the "
                        "pace no person beats")
    parser.add_argument("--world", metavar="FILE", help="the world file the plays are of "
                        "(default: the --config design's study.world, else Pharmacy World)")
    parser.add_argument("--stories", metavar="FILE", help="the world's stories (needed for "
                        "another world than Pharmacy World)")
    parser.add_argument("--mapping", metavar="FILE", help="the world's event mapping (needed "
                        "for another world than Pharmacy World)")
    parser.add_argument("--include-too-fast", action="store_true",
                        help="keep plays with a step faster than a person acts in the "
                             "summary, the comparisons and human-played")
    parser.add_argument("--compare", nargs="+", metavar="POLICY", default=None,
                        help="policy directories or agent names (quixote, baseline, human, "
                             "human-played)")
    parser.add_argument("--json", action="store_true", help="print the comparison as JSON")
    parser.add_argument("--resamples", type=COUNT, default=2000, help="bootstrap resamples")
    parser.add_argument("--seed", type=SEED, default=0, help="training and bootstrap seed")
    parser.add_argument("--episodes", type=EPISODES, default=None,
                        help="training episodes for quixote/baseline (default: the paper's)")
    parser.add_argument("--cache", metavar="DIR", default="policies", help="policy cache")
    parser.set_defaults(handler=_humans)
    one_line_errors(parser)


def _humans(args: argparse.Namespace) -> int:
    # Imported when the command runs: registering it (as every ``quixote`` command does)
    # loads neither the world, SQLAlchemy nor matplotlib.
    from agents.scenario import Scenario
    from analysis.play_summary import summarise_plays, summary_text
    from replays.human_plays import load_plays
    from study_server.design import load_design

    if args.db and not args.out:
        raise ValueError("--db needs --out DIR: the folder to export the plays into")
    design = load_design(args.config) if args.db or args.config else None
    world = args.world or (design.world if design is not None else None)
    given = {"world_path": world, "stories_path": args.stories, "mapping_path": args.mapping}
    scenario = Scenario(**{key: Path(value) for key, value in given.items() if value})
    if args.db:
        # the subcommand's own stage, loaded when it runs: quixote --help stays fast
        from quixote.study_database import check_study_database
        from study_server.phases.play.export import export_plays
        from study_server.storage.db import create_study_engine

        check_study_database(args.db, ("sessions", "plays", "play_steps"))
        floor = design.phase_settings["play"].min_step_seconds
        engine = create_study_engine(args.db)
        try:
            index = export_plays(engine, args.out, args.include_preview, scenario,
                                 min_step_seconds=floor)
        finally:
            engine.dispose()
        folder = Path(args.out)
        print(f"wrote {len(index['plays'])} plays as replays and plays.json into {folder}")
        repeated = sum(1 for entry in index["plays"] if entry.get("prolific_attempts", 1) > 1)
        if repeated:
            print(f"{repeated} of them from a repeated Prolific ID (prolific_attempts > 1 in "
                  "plays.json: each attempt its own participant)")
    else:
        folder = Path(args.plays)
    plays = load_plays(folder)
    other = sorted({play.world for play in plays} - {scenario.world_map.name})
    if other:
        raise ValueError(f"{folder}: the plays are of {', '.join(other)}, not of "
                         f"{scenario.world_map.name}; name their world with --world FILE "
                         "(or --config DESIGN)")
    fast = [play for play in plays if play.too_fast]
    if fast and not args.include_too_fast:
        plays = [play for play in plays if not play.too_fast]
        print(f"left out {len(fast)} of {len(plays) + len(fast)} plays as too fast for a "
              "person (a step sooner than the design's play.min_step_seconds; too_fast in "
              "plays.json): not in the summary, the comparisons or human-played "
              "(--include-too-fast keeps them)")
    summary = summarise_plays(plays, scenario.world_map)
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
        Path(args.out, "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    if not args.compare:
        print(summary_text(summary), end="")
        return 0
    results = _compare(args, scenario, plays)
    if args.out:
        # matplotlib only when a picture is drawn (--out)
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # noqa: E402 -- after the backend is chosen

        from analysis.believability import plot_believability

        axes = plot_believability(results)
        figure = Path(args.out, "believability.png")
        axes[0].figure.savefig(figure, dpi=120)
        plt.close(axes[0].figure)
    if args.json:
        print(json.dumps({"believability": [r.to_dict() for r in results]}, indent=1))
        return 0
    print(summary_text(summary), end="")
    print(f"\n{'agent':<22} cond  plays  same (95% interval)    distance (95% interval)")
    for r in results:
        print(f"{r.agent:<22} {r.condition:<5} {r.plays:>5}  {r.same:.2f} [{r.same_low:.2f}, "
              f"{r.same_high:.2f}]     {r.distance:.3f} [{r.distance_low:.3f}, "
              f"{r.distance_high:.3f}]")
    if args.out:
        print(f"\nwrote {Path(args.out, 'believability.png')}")
    return 0


def _compare(args: argparse.Namespace, scenario, plays) -> list:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.conditions import Condition
    from agents.errands import PlayedHumanPolicy, errand_sequence
    from agents.policies import AGENTS, HumanPolicy, load_policy, obtain_policies
    from agents.rollout import rollout
    from analysis.believability import believability
    from replays.human_plays import played_sequences

    trained = None
    results = []
    for name in args.compare:  # an agent's name first: ./quixote is the directory
        if name == "human-played":
            policy = PlayedHumanPolicy(scenario.story_mdp, played_sequences(
                plays, include_too_fast=args.include_too_fast))
            label = name
        elif name == "human":
            policy, label = HumanPolicy(scenario.story_mdp), name
        elif name in AGENTS:
            if trained is None:
                kwargs = {} if args.episodes is None else {"episodes": args.episodes}
                trained = obtain_policies(scenario, seed=args.seed, cache_dir=args.cache,
                                          **kwargs)
            policy, label = trained[name], name
        elif Path(name).is_dir():
            policy = load_policy(name, scenario)
            label = f"{policy.agent} ({Path(name).name})"
        else:
            raise ValueError(f"unknown policy {name!r}; expected a policy directory or one of "
                             f"{', '.join([*AGENTS, 'human-played'])}")
        conditions = [c for c in Condition if not isinstance(policy, PlayedHumanPolicy)
                      or c.label in policy.sequences]
        errands = {}
        for condition in conditions:
            run = rollout(policy, condition, scenario.tree, scenario.mapping)
            errands[condition.label] = errand_sequence(scenario.world_map, condition,
                                                       run.actions)
        results += believability(label, errands, plays, resamples=args.resamples,
                                 seed=args.seed)
    return results
