"""Subcommands of ``quixote`` contributed by the ``agents`` package: the world, the stories,
the tree, training and rollouts."""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

from agents.option_checks import require_at_least
from agents.story_learning.cli import register_stories_subcommands

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's subcommands to the ``quixote`` parser."""
    world = subparsers.add_parser(
        "world", help="print the map, its legend and the action table; check a world file",
        description="Print a world's map, its legend and the action table (default: Pharmacy "
                    "World). 'check FILE': say in one line what is wrong with a world file, "
                    "naming file, line and field, or print the world (map, actions, a "
                    "shortest honest errand per condition).",
    )
    world.add_argument("--world", metavar="FILE", help="a world file (default: Pharmacy World, "
                       "agents/data/worlds/pharmacy.toml)")
    world.add_argument("--map", metavar="FILE", help="a map file (default: the world's own)")
    world.add_argument("--png", metavar="FILE", help="also write a picture of the map")
    world.set_defaults(handler=_world, world_command=None)
    world_commands = world.add_subparsers(dest="world_command", metavar="{check}")
    check = world_commands.add_parser(
        "check", help="check a world file by its schema, its meaning and a search of its "
                      "states",
        description="Check a world file: its JSON Schema, every name it uses, its effects, "
                    "shortcuts and conditions, and by search that the goal can be reached "
                    "without a shortcut in every condition. Print what is wrong in one line, "
                    "or the world.")
    check.add_argument("file", metavar="FILE", help="the world file")
    check.add_argument("--map", metavar="FILE", dest="check_map",
                       help="check it on this map file instead of its own grid")

    stories = subparsers.add_parser(
        "stories", help="regenerate the story corpus from the plot graph, or learn one from "
                        "written stories",
        description="Without a subcommand: enumerate the plot graph's legal orderings and "
                    "write the clean corpus (deterministic: the graph file holds its seed). "
                    "'learn': learn a plot graph, clean corpus and mapping from stories "
                    "written in English.",
    )
    stories.add_argument("--plot-graph", metavar="FILE", help="plot graph (default: shipped)")
    stories.add_argument("--out", metavar="FILE", help="corpus file to write "
                         "(default: the shipped agents/data/stories.jsonl)")
    stories.set_defaults(handler=_stories)
    register_stories_subcommands(stories)

    tree = subparsers.add_parser(
        "tree", help="build the trajectory tree of a story corpus",
        description="Build the trajectory tree; print its size and event importances.",
    )
    tree.add_argument("--stories", metavar="FILE", help="story corpus (default: shipped)")
    tree.add_argument("--world", metavar="FILE",
                      help="the world whose actions --mapping names (default: Pharmacy World)")
    tree.add_argument("--mapping", metavar="FILE",
                      help="check the corpus's events against this mapping and remove the "
                           "events it removes (default: a given --stories file is taken as "
                           "it is; the shipped corpus is checked against the shipped mapping)")
    tree.add_argument("--json", action="store_true", help="print {stories, nodes, importance}")
    tree.add_argument("--dot", metavar="FILE", help="also write the tree in Graphviz DOT")
    tree.add_argument("--tree-json", metavar="FILE", help="also write the whole tree as JSON")
    tree.set_defaults(handler=_tree)

    train = subparsers.add_parser(
        "train", help="train Quixote, the baseline or the locality agent",
        description="Train an agent with Q-learning (the paper's settings by default) or solve "
                    "its MDP exactly; write a policy directory (q.npy, metadata.json).",
    )
    train.add_argument("--agent", choices=("quixote", "baseline", "locality"), required=True)
    train.add_argument("--out", metavar="DIR", required=True, help="policy directory to write")
    train.add_argument("--episodes", type=int, default=200_000)
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--alpha", type=float, default=0.5)
    train.add_argument("--alpha-end", type=float, default=None,
                       help="decay alpha linearly to this value (off by default)")
    train.add_argument("--solver", choices=("q-learning", "exact"), default="q-learning",
                       help="'exact': value iteration instead of learning")
    train.add_argument("--expected-outcomes", action="store_true",
                       help="update an examination towards the mean of its two outcomes")
    train.add_argument("--optimistic", action="store_true",
                       help="start Q at an upper bound on the return (the story still to pay)")
    train.add_argument("--min-support", type=int, default=1, metavar="K",
                       help="prune tree branches told by fewer than K stories (default 1: "
                            "the paper's rule)")
    _scenario_arguments(train)
    train.set_defaults(handler=_train)

    roll = subparsers.add_parser(
        "rollout", help="roll a policy out under a condition",
        description="Roll out a trained policy (or the scripted human) with the examinations "
                    "forced by a condition, and judge it against the full tree.",
    )
    source = roll.add_mutually_exclusive_group(required=True)
    source.add_argument("--policy", metavar="DIR", help="a policy directory from quixote train")
    source.add_argument("--agent", choices=("human", "human-played"),
                        help="the scripted human agent, or the data-driven one (the most "
                             "common errand sequence of people's plays, from --plays)")
    roll.add_argument("--plays", metavar="DIR", help="with --agent human-played: a folder of "
                      "plays (quixote humans --out DIR)")
    roll.add_argument("--condition", choices=("C1", "C2", "C3"), required=True)
    roll.add_argument("--json", action="store_true", help="print the rollout as JSON")
    _scenario_arguments(roll)
    roll.set_defaults(failure_probability=None)  # to tell a given value from the default
    # --agent human-played reads people's plays, which are replays: the replays package, which
    # reads them, sets played_human (replays.cli.register), so agents imports nothing above it.
    roll.set_defaults(handler=_rollout, played_human=None)

    experiments = subparsers.add_parser(
        "experiments", help="the robustness experiments of the paper's section 6",
        description="Sweeps of training jobs: 'missing' removes events (or nodes) from the tree, "
                    "'ambiguous' maps events to actions by word vectors. Jobs run in local "
                    "processes (--jobs) or on a Dask cluster (--scheduler).",
    )
    experiments.add_argument("experiment", choices=("missing", "ambiguous"))
    experiments.add_argument("--out", metavar="DIR", required=True, help="report folder")
    experiments.add_argument("--jobs", type=int, default=1, help="local worker processes")
    experiments.add_argument("--scheduler", metavar="ADDRESS",
                             help="a Dask scheduler, e.g. tcp://10.0.0.5:8786")
    experiments.add_argument("--episodes", type=int, default=200_000)
    experiments.add_argument("--seeds", type=int, default=3,
                             help="Q-learning seeds per variant (beside value iteration)")
    experiments.add_argument("--nodes", metavar="all|N", default=None,
                             help="missing: remove single nodes instead of events: all of them, "
                                  "or a seeded sample of N (long: opt-in)")
    experiments.add_argument("--sample-seed", type=int, default=0)
    experiments.add_argument("--vectors", choices=("glove", "lexical"), default="glove",
                             help="ambiguous: GloVe 6B 50d (optional extra) or the lexical "
                                  "fallback")
    experiments.add_argument("--thresholds", default=None,
                             help="ambiguous: comma-separated cosine thresholds (default: "
                                  "agents.experiments.ambiguous.DEFAULT_THRESHOLDS)")
    experiments.add_argument("--centre", action="store_true",
                             help="ambiguous: mean-centre the phrase vectors")
    experiments.set_defaults(handler=_experiments)


def _scenario_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", metavar="FILE",
                        help="world file (default: Pharmacy World); another world needs its "
                             "own --stories and --mapping")
    parser.add_argument("--map", metavar="FILE", help="map file (default: the world's own)")
    parser.add_argument("--stories", metavar="FILE", help="story corpus (default: shipped)")
    parser.add_argument("--mapping", metavar="FILE",
                        help="event-to-action mapping, e.g. a learned mapping.toml "
                             "(default: the hand-made one)")
    parser.add_argument("--failure-probability", type=float, default=None,
                        help="probability an uncertain action fails (default: the world "
                             "file's, 0.25 for the examination)")


def _scenario(args: argparse.Namespace):
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.scenario import Scenario

    kwargs = {"failure_probability": args.failure_probability,
              "min_support": getattr(args, "min_support", 1)}
    if args.world:
        kwargs["world_path"] = Path(args.world)
    if args.map:
        kwargs["map_path"] = Path(args.map)
    if args.stories:
        kwargs["stories_path"] = Path(args.stories)
    if args.mapping:
        kwargs["mapping_path"] = Path(args.mapping)
    return Scenario(**kwargs)


def _world(args: argparse.Namespace) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.world_file import load_world

    if args.world_command == "check":
        # the subcommand's own stage, loaded when it runs: quixote --help stays fast
        from agents.world_check import check_world, describe_world

        world = load_world(args.file, map_path=args.check_map)
        tables, errands = check_world(world)
        print(describe_world(world, tables, errands), end="")
        return 0
    world = load_world(args.world, map_path=args.map)
    print(f"{world.name}, {world.width} x {world.height} (x to the right, y down)\n")
    for y, row in enumerate(world.rows()):
        print(f"  {y:>2} {row}")
    print("\nLegend: . open ground   # wall")
    for number, place in enumerate(world.rules.places):
        x, y = world.buildings[number]
        print(f"  {place.letter}  {place.name:<16} door at ({x}, {y})")
    print("\nActions:")
    places = [("outside", None), *((name, p) for p, name in enumerate(world.place_names))]
    for where, place in places:
        labels = []
        for action in world.actions_at(place):
            if world.rules.actions[action].kind == "enter":
                labels.append(f"{world.rules.actions[action].label} <place>")
            else:
                labels.append(world.action_label(action, place))
        print(f"  {where:<16} {', '.join(labels)}")
    if args.png:
        # matplotlib only when a picture is drawn
        import matplotlib

        matplotlib.use("Agg")
        # the subcommand's own stage, loaded when it runs: quixote --help stays fast
        from agents.world_drawing import save_map_png

        save_map_png(world, args.png)
        print(f"\nwrote {args.png}")
    return 0


def _stories(args: argparse.Namespace) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.stories import default_corpus_path, generate_corpus, load_plot_graph, write_corpus
    from agents.tree import TrajectoryTree

    graph = load_plot_graph(args.plot_graph)
    stories = generate_corpus(graph)
    out = Path(args.out) if args.out else default_corpus_path()
    write_corpus(stories, out)
    tree = TrajectoryTree.from_stories([s.names for s in stories])
    distinct = len({s.names for s in stories})
    orderings = (f"{len(graph.tellings)} told orderings (the graph allows more)"
                 if graph.untold_orderings == "allowed"
                 else f"{len(graph.legal_orderings())} legal orderings")
    print(f"{orderings}, {len(stories)} stories ({distinct} distinct), {tree.n_nodes} tree "
          f"nodes -> {out}")
    return 0


def _tree(args: argparse.Namespace) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.mapping import load_mapping
    from agents.stories import load_corpus
    from agents.tree import TrajectoryTree

    world = None
    if args.world:
        # the subcommand's own stage, loaded when it runs: quixote --help stays fast
        from agents.world_file import load_world

        world = load_world(args.world)
        if not args.mapping:
            raise ValueError("--world names the world whose actions a mapping names; give "
                             "--mapping FILE too (and --stories FILE)")
    mapping = load_mapping(args.mapping, world) if args.mapping else None
    if mapping is not None:
        stories = load_corpus(args.stories, mapping.vocabulary)
    else:
        stories = load_corpus(args.stories, any_event=args.stories is not None)
    tree = TrajectoryTree.from_stories([s.names for s in stories])
    for event in mapping.removed if mapping is not None else ():
        tree = tree.without_event(event)
    if args.dot:
        Path(args.dot).write_text(tree.to_dot())
    if args.tree_json:
        Path(args.tree_json).write_text(tree.to_json())
    if args.json:
        print(json.dumps({"stories": len(stories), "nodes": tree.n_nodes,
                          "importance": tree.importance}, indent=2))
        return 0
    print(f"{len(stories)} stories, {tree.n_nodes} nodes, {len(tree.leaves())} leaves")
    print("event importance (share of stories containing the event):")
    for event, share in sorted(tree.importance.items(), key=lambda kv: -kv[1]):
        print(f"  {event:<26} {share:.3f}")
    return 0


def _train(args: argparse.Namespace) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.optimality import compare_with_exact
    from agents.policies import UnactableStoriesWarning, save_policy, train_policy
    from agents.qlearning import QLearningConfig
    from agents.story_learning.learned_folder import WARNINGS_FILE

    require_at_least(("--seed", args.seed, 0))
    started = time.perf_counter()
    config = QLearningConfig(episodes=args.episodes, seed=args.seed, alpha=args.alpha,
                             alpha_end=args.alpha_end, expected_outcomes=args.expected_outcomes,
                             optimistic=args.optimistic)
    scenario = _scenario(args)
    learned_warnings = Path(scenario.stories_path).with_name(WARNINGS_FILE)
    if learned_warnings.is_file():  # a folder of quixote stories learn: say what it said
        said = learned_warnings.read_text(encoding="utf-8").splitlines()
        for line in said:
            print(f"quixote train: warning from {learned_warnings}: {line}", file=sys.stderr)
    unactable = [] if args.agent == "baseline" else scenario.unactable_edges
    if unactable:  # before training, one line each
        print(f"quixote train: warning: {len(unactable)} tree edge(s) cannot be acted out in "
              f"the world; training anyway:", file=sys.stderr)
        for edge in unactable:
            print(f"  {edge.describe()}", file=sys.stderr)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnactableStoriesWarning)  # told above
        policy = train_policy(scenario, args.agent, config, solver=args.solver, progress=True)
    optimality = None
    if args.solver == "q-learning":  # value iteration costs a fraction of Q-learning's time
        optimality = compare_with_exact(policy)
        policy.metadata["optimality"] = optimality.to_dict()
    policy.metadata["seconds"]["total_process"] = round(time.perf_counter() - started, 4)
    save_policy(policy, args.out)
    seconds = policy.metadata["seconds"]
    print(f"{args.agent}: {policy.mdp.n_states} states, tables {seconds['build_tables']:.2f} s, "
          f"{args.solver} {seconds['learn']:.2f} s -> {args.out}")
    if optimality is not None:
        for line in optimality.lines():
            print(f"  {line}")
    return 0


def _rollout(args: argparse.Namespace) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.policies import HumanPolicy, load_policy
    from agents.rollout import rollout
    from agents.world_file import is_default_world

    if args.policy:
        given = [flag for flag, value in (("--world", args.world), ("--map", args.map),
                                          ("--failure-probability", args.failure_probability))
                 if value is not None]
        if given:
            raise ValueError(f"{' and '.join(given)} cannot change a trained policy: it acts "
                             f"in the world, on the map and with the failure probability it "
                             f"was trained with (see its metadata.json); train another with "
                             f"quixote train {' '.join(given)} ...")
        policy = load_policy(args.policy)
        scenario_tree, mapping = _judging_inputs(args, policy)
    else:
        scenario = _scenario(args)
        policy = _human_policy(args, scenario) if args.agent == "human-played" else (
            HumanPolicy(scenario.story_mdp))
        scenario_tree, mapping = scenario.tree, scenario.mapping
    result = rollout(policy, args.condition, scenario_tree, mapping)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0
    world = policy.mdp.world.world
    print(f"{result.agent} in {result.condition.label} "
          f"({world.condition_description(result.condition)}): "
          f"{len(result.steps)} steps, return {result.total_return:.2f}, "
          f"{'acceptable' if result.acceptable else 'NOT acceptable: ' + result.problem}")
    if result.agent != "baseline":
        what = ("a failed examination adds events, so returns under C2 and C3 exceed C1's"
                if is_default_world(world.rules.source) else
                "a story with more events pays more, so returns differ between conditions")
        print(f"  (the story reward pays for every event: {what})")
    for i, step in enumerate(result.steps, start=1):
        events = f"  [{', '.join(step.events)}]" if step.events else ""
        print(f"  {i:>3} {step.label}{events}")
    return 0


def _human_policy(args: argparse.Namespace, scenario):
    """The data-driven human agent from the plays of ``--plays``, made by the reader of plays
    that the replays package contributes (``args.played_human``)."""
    if not args.plays:
        raise ValueError("--agent human-played needs --plays DIR (quixote humans --out DIR)")
    if args.played_human is None:
        raise ValueError("--agent human-played needs the replays package's subcommands "
                         "registered, which read the plays")
    return args.played_human(scenario, args.plays)


def _judging_inputs(args: argparse.Namespace, policy):
    """The full tree and the mapping a rollout is judged against.

    A policy trained with the hand-made mapping is judged on its own corpus (or --stories);
    one trained with another mapping (a learned one) on the hand-made corpus and mapping,
    unless --stories and --mapping say otherwise: a proposed mapping may give one action
    several events, which the hand-made translation of actions into events does not allow.
    A policy of another world than Pharmacy World is judged on its own corpus and mapping.
    """
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.mapping import default_mapping_path
    from agents.scenario import Scenario
    from agents.world_file import is_default_world

    recorded = policy.metadata["scenario"]
    hand_made = Path(recorded["mapping"]["path"]).resolve() == default_mapping_path().resolve()
    kwargs = {"map_path": recorded["map"]["path"]}
    if "world" in recorded:
        kwargs["world_path"] = recorded["world"]["path"]
    if not is_default_world(policy.mdp.world.world.rules.source):
        hand_made = True  # another world's mapping is its own: there is no other to judge by
        kwargs.setdefault("mapping_path", recorded["mapping"]["path"])
    if args.mapping:
        kwargs["mapping_path"] = args.mapping
    if args.stories:
        kwargs["stories_path"] = args.stories
    elif hand_made and not args.mapping:
        kwargs["stories_path"] = recorded["stories"]["path"]
    scenario = Scenario(**kwargs)
    return scenario.tree, scenario.mapping


def _experiments(args: argparse.Namespace) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.experiments import make_executor, run_sweep

    require_at_least(("--jobs", args.jobs, 1), ("--episodes", args.episodes, 1),
                     ("--seeds", args.seeds, 1), ("--sample-seed", args.sample_seed, 0))
    seeds = tuple(range(args.seeds))
    if args.experiment == "missing":
        # the subcommand's own stage, loaded when it runs: quixote --help stays fast
        from agents.experiments.missing import (
            missing_event_jobs,
            missing_node_jobs,
            write_missing_report,
        )
        from agents.scenario import Scenario

        tree = Scenario().tree
        if args.nodes is None:
            jobs = missing_event_jobs(sorted(tree.importance), seeds, args.episodes)
        else:
            sample = None if args.nodes == "all" else int(args.nodes)
            jobs = missing_node_jobs(tree.n_nodes, sample, args.sample_seed, seeds,
                                     args.episodes)
        with make_executor(args.jobs, args.scheduler) as executor:
            results = run_sweep(jobs, executor)
        summary = write_missing_report(results, args.out)
        print(Path(args.out, "missing.md").read_text())
        return 0 if not summary["failed_jobs"] else 1

    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from agents.experiments.ambiguous import (
        DEFAULT_THRESHOLDS,
        plan_ambiguous,
        write_ambiguous_report,
    )
    from agents.word_vectors import vectors_by_name

    thresholds = DEFAULT_THRESHOLDS
    if args.thresholds is not None:
        try:
            thresholds = tuple(float(t) for t in args.thresholds.split(","))
        except ValueError:
            raise ValueError(f"--thresholds {args.thresholds!r}: expected numbers separated "
                             f"by commas, e.g. 0.9,0.95") from None
    plan = plan_ambiguous(vectors_by_name(args.vectors), thresholds, seeds=seeds,
                          episodes=args.episodes, centre=args.centre)
    with make_executor(args.jobs, args.scheduler) as executor:
        results = run_sweep(plan.jobs, executor)
    summary = write_ambiguous_report(plan, results, args.out, args.vectors)
    print(Path(args.out, "ambiguous.md").read_text())
    return 0 if not summary["failed_jobs"] else 1
