"""Subcommands of ``quixote`` contributed by the ``replays`` package.

``quixote replays --out DIR`` trains (or reuses) the policies and writes every replay,
``manifest.json`` and each replay's rendered outputs; ``--show FILE`` prints one replay as
text; ``--render FILE --out DIR`` renders an existing replay file.
"""

from __future__ import annotations

import argparse
import os
from typing import TYPE_CHECKING

from agents.option_checks import require_at_least

if TYPE_CHECKING:
    from agents.errands import PlayedHumanPolicy
    from agents.scenario import Scenario

__all__ = ["played_human_policy", "register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's subcommands to the ``quixote`` parser."""
    parser = subparsers.add_parser(
        "replays", help="write every agent x condition replay, or show one",
        description="Write the replay of each agent (quixote, baseline, human, locality) under "
                    "each condition (C1, C2, C3) with a manifest and rendered outputs, training the "
                    "policies or reusing cached ones; or print one replay as text.",
    )
    action = parser.add_mutually_exclusive_group(required=True)
    action.add_argument("--out", metavar="DIR", help="write the twelve replays into DIR")
    action.add_argument("--show", metavar="FILE", help="print one replay file as text")
    parser.add_argument("--render", metavar="FILE",
                        help="with --out: render this existing replay file instead of "
                             "generating them all")
    parser.add_argument("--plays", metavar="DIR", help="also the data-driven human agent "
                        "(human-played) from a folder of people's plays (quixote humans --out)")
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--episodes", type=int, default=None,
                        help="training episodes (default: the paper's 200,000)")
    parser.add_argument("--cache", metavar="DIR", default=None,
                        help="policy cache, one folder per settings hash (default ./policies)")
    parser.add_argument("--media", default="all", metavar="KINDS",
                        help="rendered outputs per replay: a comma-separated list of html, gif, "
                             "mp4, storyboard, or all (default), or none")
    parser.add_argument("--world", metavar="FILE",
                        help="world file (default: Pharmacy World); another world needs its "
                             "own --stories and --mapping")
    parser.add_argument("--stories", metavar="FILE",
                        help="story corpus to train on (default: shipped), e.g. a learned "
                             "stories.jsonl")
    parser.add_argument("--mapping", metavar="FILE",
                        help="event-to-action mapping (default: the hand-made one), e.g. a "
                             "learned mapping.toml; the replays are then judged against the "
                             "hand-made corpus and mapping")
    parser.add_argument("--jobs", type=int, default=min(4, os.cpu_count() or 1),
                        help="processes rendering in parallel (default: up to 4)")
    parser.set_defaults(handler=_replays)
    rollout = subparsers.choices.get("rollout")  # agents' (quixote rollout --agent human-played)
    if rollout is not None:
        rollout.set_defaults(played_human=played_human_policy)


def played_human_policy(scenario: Scenario, plays: str) -> PlayedHumanPolicy:
    """The data-driven human agent of ``scenario`` from the folder of plays ``plays``."""
    from agents.errands import PlayedHumanPolicy  # the subcommand's run, not quixote --help
    from replays.human_plays import load_plays, played_sequences

    return PlayedHumanPolicy(scenario.story_mdp, played_sequences(load_plays(plays)))


def _replays(args: argparse.Namespace) -> int:
    from pathlib import Path

    require_at_least(("--jobs", args.jobs, 1), ("--episodes", args.episodes, 1),
                     ("--seed", args.seed, 0))  # before any training, rendering or folder
    if args.show:
        from replays.replay_format import load_replay
        from replays.text_view import replay_text

        print(replay_text(load_replay(args.show)), end="")
        return 0

    import matplotlib

    matplotlib.use("Agg")
    from replays.media import parse_media_kinds, write_media_many

    kinds = parse_media_kinds(args.media)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.render:
        from replays.replay_format import load_replay

        source = Path(args.render)
        replay = load_replay(source)
        for path in write_media_many([(replay, source.stem)], out, kinds):
            print(f"wrote {path}")
        return 0

    from agents.scenario import Scenario
    from replays.generation import (
        DEFAULT_CACHE_DIR,
        record_replays,
        replay_file_name,
        write_replays,
    )

    inputs = {}
    if args.world:
        inputs["world_path"] = Path(args.world)
    if args.stories:
        inputs["stories_path"] = Path(args.stories)
    if args.mapping:
        inputs["mapping_path"] = Path(args.mapping)
    played = None
    if args.plays:
        from replays.human_plays import load_plays, played_sequences

        played = played_sequences(load_plays(args.plays))
    # Replays of a learned corpus and mapping are judged against the hand-made ones.
    generated = record_replays(seed=args.seed, episodes=args.episodes,
                               cache_dir=args.cache or DEFAULT_CACHE_DIR,
                               scenario=Scenario(**inputs), report=print,
                               played_errands=played,
                               judge=Scenario() if args.mapping and not args.world else None)
    write_replays(generated, out)
    for item in generated:
        summary = item.replay["summary"]
        print(f"{replay_file_name(item.agent, item.condition):<18} {summary['steps']:>3} steps, "
              f"{'acceptable' if summary['acceptable'] else 'NOT acceptable'}")
    items = [(item.replay, Path(replay_file_name(item.agent, item.condition)).stem)
             for item in generated]
    written = write_media_many(items, out, kinds, jobs=args.jobs)
    print(f"wrote {len(generated)} replays, manifest.json and {len(written)} rendered files "
          f"into {out}")
    return 0
