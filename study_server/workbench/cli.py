"""``quixote workbench ...``: every action of the workbench's pages, on the same database.

Each edit names the version it is made on with ``--base N`` (default: the latest), and is
refused, as on the page, when the project changed in what it touches. ``create`` makes the
database when there is none; every other action on a database that does not exist or is
empty is one line naming it (exit 2), and makes nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agents.story_learning.clustering_names import CLUSTERINGS
from analysis.cli_options import one_line_errors
from study_server.cli_ranges import EPISODES, SEED, VERSION

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``quixote workbench`` and its subcommands."""
    parser = subparsers.add_parser(
        "workbench", help="stories -> events -> mapping -> agent, as on the workbench pages",
        description="The workbench's actions on the study's database: projects, stories, "
                    "event edits, thresholds, the mapping, what the agent will do, versions, "
                    "training and publishing.")
    parser.add_argument("--db", metavar="URL", help="database URL (default: the instance "
                        "folder's SQLite file, as quixote serve)")
    parser.add_argument("--instance", metavar="DIR", default="instance",
                        help="instance folder (default ./instance)")
    parser.add_argument("--config", metavar="FILE", help="study design to publish into "
                        "(default: shipped)")
    commands = parser.add_subparsers(dest="action", metavar="ACTION", required=True)

    def command(name: str, help_text: str, project: bool = True, base: bool = False):
        sub = commands.add_parser(name, help=help_text, description=help_text)
        if project:
            sub.add_argument("project", help="project id or name")
        if base:
            sub.add_argument("--base", type=VERSION, help="the version the edit is made on "
                             "(default: the latest)")
        sub.set_defaults(handler=_run, workbench_action=name)
        return one_line_errors(sub)

    command("projects", "list the projects", project=False).add_argument("--search", default="")
    create = command("create", "create a project", project=False)
    create.add_argument("name")
    create.add_argument("--world", default="pharmacy.toml", metavar="FILE",
                        help="the shipped world file (agents/data/worlds/) whose actions the "
                             "project's events become (default: pharmacy.toml, Pharmacy "
                             "World)")
    up = command("upload", "new stories from a file ('-': standard input)", base=True)
    up.add_argument("file")
    up.add_argument("--format", default="auto",
                    choices=("auto", "plain", "numbered", "jsonl", "clean"))
    show = command("show", "the project: events, mapping, what the agent will do")
    show.add_argument("--version", type=VERSION)
    show.add_argument("--json", action="store_true")
    command("events", "the events and discarded sentences as JSON").add_argument(
        "--version", type=VERSION)
    rename = command("rename", "rename an event", base=True)
    rename.add_argument("event")
    rename.add_argument("name")
    merge = command("merge", "merge two events (the first's name, or --name)", base=True)
    merge.add_argument("first")
    merge.add_argument("second")
    merge.add_argument("--name")
    split = command("split", "split sentences of an event into a new event", base=True)
    split.add_argument("event")
    split.add_argument("name")
    split.add_argument("--sentences", required=True, help="comma-separated sentence ids")
    move = command("move", "move a sentence (or a discarded one) to an event", base=True)
    move.add_argument("sentence")
    move.add_argument("to")
    command("discard", "discard an event", base=True).add_argument("event")
    thresholds = command("thresholds", "set learning thresholds and the clustering",
                         base=True)
    thresholds.add_argument("--precedence-confidence", type=float)
    thresholds.add_argument("--exclusion-threshold", type=float)
    thresholds.add_argument("--min-event-size", type=int)
    thresholds.add_argument("--clustering", choices=CLUSTERINGS,
                            help="one-cut (the default) or consensus, as quixote stories "
                                 "learn --clustering")
    mapping = command("map", "choose the actions of an event", base=True)
    mapping.add_argument("event")
    mapping.add_argument("actions", nargs="*", help="action labels, e.g. 'Withdraw money'")
    group = mapping.add_mutually_exclusive_group()
    group.add_argument("--none", action="store_true", help="no action: remove it from the tree")
    group.add_argument("--proposal", action="store_true", help="back to the matcher's proposal")
    agent = command("agent", "what the agent will do under C1-C3 (exact solver)")
    agent.add_argument("--version", type=VERSION)
    agent.add_argument("--json", action="store_true")
    command("versions", "every version of a project")
    compare = command("compare", "what changed between two versions")
    compare.add_argument("old", type=VERSION)
    compare.add_argument("new", type=VERSION)
    command("restore", "restore an old version (as a new version)", base=True).add_argument(
        "version", type=VERSION)
    train = command("train", "train the agent with Q-learning (in the foreground)")
    train.add_argument("--version", type=VERSION)
    train.add_argument("--episodes", type=EPISODES, default=200_000)
    train.add_argument("--seed", type=SEED, default=0)
    train.add_argument("--expected-outcomes", action="store_true", help="update an "
                       "examination towards the mean of its two outcomes")
    train.add_argument("--optimistic", action="store_true", help="start Q at the story "
                       "reward still to pay")
    publish = command("publish", "publish a trained agent into a study design", project=False)
    publish.add_argument("job")
    publish.add_argument("name", help="wb-<name>")


def _service(args: argparse.Namespace):
    # The workbench's modules are imported when a command runs: registering the command (as
    # every ``quixote`` command does) loads neither SQLAlchemy nor the story learner.
    from quixote.study_database import MADE_BY, check_study_database
    from study_server.design import load_design
    from study_server.storage.db import create_study_engine, sqlite_url
    from study_server.storage.schema import init_db
    from study_server.workbench.service import WorkbenchService

    instance = Path(args.instance).resolve()
    url = args.db or sqlite_url(instance / "study.sqlite3")
    if args.workbench_action != "create":  # only a first project makes the database
        check_study_database(url, ("schema_version",),
                             f"{MADE_BY} or `quixote workbench create`")
    instance.mkdir(parents=True, exist_ok=True)
    engine = create_study_engine(url)
    init_db(engine)
    return WorkbenchService(engine, instance / "workbench", load_design(args.config), url)


def _edit(args: argparse.Namespace) -> dict | None:
    name = args.workbench_action
    if name == "rename":
        return {"op": "rename", "event": args.event, "name": args.name}
    if name == "merge":
        return {"op": "merge", "events": [args.first, args.second],
                **({"name": args.name} if args.name else {})}
    if name == "split":
        return {"op": "split", "event": args.event, "name": args.name,
                "sentences": [s.strip() for s in args.sentences.split(",") if s.strip()]}
    if name == "move":
        return {"op": "move", "sentence": args.sentence, "to": args.to}
    if name == "discard":
        return {"op": "discard", "event": args.event}
    if name == "restore":
        return {"op": "restore", "version": args.version}
    if name == "thresholds":
        values = {k: v for k, v in (("precedence_confidence", args.precedence_confidence),
                                    ("exclusion_threshold", args.exclusion_threshold),
                                    ("min_event_size", args.min_event_size),
                                    ("clustering", args.clustering)) if v is not None}
        return {"op": "thresholds", "values": values}
    if name == "map":
        actions = None if args.proposal else [] if args.none else list(args.actions)
        return {"op": "map", "event": args.event, "actions": actions}
    return None


def _print_agent(view: dict) -> None:
    for c in view["learned"]["agent"]:
        verdict = "acceptable" if c["acceptable"] else f"NOT acceptable: {c['problem']}"
        print(f"{c['condition']}: {verdict}")
        for errand in c["errands"]:
            print(f"    {errand}")


def _run(args: argparse.Namespace) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from study_server.workbench.event_edits import EditError
    from study_server.workbench.learning import StoryError
    from study_server.workbench.store import Conflict, NotFound

    try:
        return _act(args)
    except (Conflict, NotFound, EditError, StoryError, KeyError) as error:
        text = error.args[0] if isinstance(error, KeyError) and error.args else str(error)
        print(f"quixote workbench {args.workbench_action}: error: {text}", file=sys.stderr)
        return 1 if isinstance(error, Conflict) else 2


def _act(args: argparse.Namespace) -> int:
    service = _service(args)
    action = args.workbench_action
    if action == "projects":
        for p in service.store.projects(args.search):
            print(f"{p['id']:>4}  {p['name']}  ({p['world']}, {p['head']} versions)")
        return 0
    if action == "create":
        made = service.create(args.name, args.world)
        print(f"project {made['id']}: {made['name']} ({args.world})")
        return 0
    if action == "publish":
        print(json.dumps(service.publish(args.job, args.name), indent=1))
        return 0
    project = service.store.project(args.project)
    base = getattr(args, "base", None) or project["head"]
    edit = _edit(args)
    if action == "upload":
        data = sys.stdin.buffer.read() if args.file == "-" else Path(args.file).read_bytes()
        done = service.upload(project["id"], base, data, args.format,
                              "<stdin>" if args.file == "-" else Path(args.file).name)
    elif edit is not None:
        done = service.edit(project["id"], base, edit)
    else:
        done = None
    if done is not None:
        print(f"version {done['version']}: {done['summary']}"
              + (f" ({done['note']})" if done["note"] else ""))
        return 0
    if action in ("show", "agent", "events"):
        view = service.overview(project["id"], args.version)
        if view["learned"] is None:
            # the subcommand's own stage, loaded when it runs: quixote --help stays fast
            from study_server.workbench.learning import StoryError

            raise StoryError(view["problem"])
        if action == "events":
            print(json.dumps({k: view["learned"][k] for k in ("events", "discarded",
                                                               "edit_errors")}, indent=1))
        elif args.json:
            out = view if action == "show" else {"version": view["version"],
                                                 "agent": view["learned"]["agent"]}
            print(json.dumps(out, indent=1))
        else:
            learned = view["learned"]
            if action == "show":
                print(f"{project['name']} ({view['world']['name']}) version "
                      f"{view['version']}: {len(learned['stories'])} stories, "
                      f"{len(learned['events'])} events, {len(learned['discarded'])} "
                      f"discarded sentences, {len(learned['dropped'])} stories dropped, "
                      f"{len(learned['joined'])} joined, clean corpus "
                      f"{learned['clean_stories']} stories, tree {learned['tree_nodes']} nodes")
                for m in learned["mapping"]:
                    chosen = ", ".join(m["choice"]) or "no action (removed)"
                    margin = "" if m["margin"] is None else f"  (margin {m['margin']:.2f})"
                    print(f"  {m['event']:<32} -> {chosen}{margin}"
                          + (f"   WARNING: {m['warning']}" if m["warning"] else ""))
                for warning in learned["warnings"]:
                    print(f"WARNING: {warning}", file=sys.stderr)
            _print_agent(view)
        return 0
    if action == "versions":
        for v in service.store.versions(project["id"]):
            print(f"{v['number']:>4}  {v['created_at'][:19]}  {v['summary']}")
        return 0
    if action == "compare":
        print(json.dumps(service.store.compare(project["id"], args.old, args.new), indent=1))
        return 0
    if action == "train":
        # the subcommand's own stage, loaded when it runs: quixote --help stays fast
        from study_server.workbench.training import RULE_OPTIONS

        options = [option for option in RULE_OPTIONS if getattr(args, option)]
        finished = service.train(project["id"], args.version, args.episodes, args.seed,
                                 options)
        print(json.dumps({k: finished[k] for k in ("id", "status", "message", "result")},
                         indent=1))
        return 0 if finished["status"] == "done" else 1
    raise ValueError(f"unknown workbench action {action!r}")
