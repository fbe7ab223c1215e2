"""Subcommands of ``quixote`` contributed by the ``study_server`` package: ``serve`` (a study
design, with waitress or granian) and ``demo`` (the default study on freshly made replays)."""

from __future__ import annotations

import argparse
import sys
from functools import partial
from pathlib import Path

from analysis.cli_options import one_line_errors
from study_server.cli_ranges import PORT, SESSIONS_PER_ADDRESS, THREADS

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's subcommands to the ``quixote`` parser."""
    serve = subparsers.add_parser(
        "serve", help="serve a study (granian if installed, else waitress; 127.0.0.1:5000)",
        description="Serve the user study of a design file with a production WSGI server.",
    )
    serve.add_argument("--config", metavar="FILE", help="study design (default: shipped)")
    serve.add_argument("--db", metavar="URL", help="SQLAlchemy database URL (default: the "
                       "design's, else an SQLite file in the instance folder)")
    serve.add_argument("--replays", metavar="DIR", help="replay folder with manifest.json")
    _server_arguments(serve)
    serve.set_defaults(handler=_serve)

    demo = subparsers.add_parser(
        "demo", help="make the replays if needed and serve the default study",
        description="Make the replays with `quixote replays --out DIR` unless DIR has them, "
                    "then serve the default study and print the participant and researcher "
                    "URLs.",
    )
    demo.add_argument("--replays", metavar="DIR", help="replay folder (default: the "
                      "instance folder's replays/)")
    _server_arguments(demo)
    demo.set_defaults(handler=_demo)


def _server_arguments(parser: argparse.ArgumentParser) -> None:
    # Here and below, the server's modules are imported when a command runs: importing this
    # module (as every ``quixote`` command does) loads neither Flask nor SQLAlchemy.
    from study_server.serving.listen import (
        DEFAULT_GRANIAN_THREADS,
        DEFAULT_HOST,
        DEFAULT_PORT,
        DEFAULT_THREADS,
        SERVERS,
    )

    parser.add_argument("--host", default=DEFAULT_HOST)
    parser.add_argument("--port", type=PORT, default=DEFAULT_PORT, help="0 picks a free port")
    parser.add_argument("--instance", metavar="DIR", help="instance folder (keys, SQLite "
                        "database; default $QUIXOTE_INSTANCE, else ./instance)")
    parser.add_argument("--server", choices=SERVERS, default="auto",
                        help="granian (the granian extra: HTTP in Rust, a shorter tail under "
                        "load) or waitress (pure Python, everywhere); auto, the default: "
                        "granian if it is installed, on Linux")
    parser.add_argument("--threads", type=THREADS, default=None, help="threads serving requests "
                        f"(default {DEFAULT_THREADS} with waitress, {DEFAULT_GRANIAN_THREADS} "
                        "with granian)")
    parser.add_argument("--sessions-per-address", type=SESSIONS_PER_ADDRESS, metavar="N",
                        default=None,
                        help="new sessions one address may start per hour (default 30; 0: "
                             "no limit)")
    parser.add_argument("--trusted-proxy", metavar="ADDR", help="address of an HTTPS reverse "
                        "proxy whose X-Forwarded-Proto and X-Forwarded-For are believed (the "
                        "session cookie is then Secure, and the per-address limit sees the "
                        "participant's address)")
    one_line_errors(parser)


def _announce(server: str, urls: dict[str, str]) -> None:
    print(f"serving with {server}", flush=True)
    print(f"participant URL: {urls['participant']}", flush=True)
    print(f"researcher URL:  {urls['researcher']}", flush=True)
    print(f"researcher token: in {urls['token']} (never printed)", flush=True)


def _run(args: argparse.Namespace, config: dict) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from study_server.serving.listen import chosen_server, server_description

    config["INSTANCE_PATH"] = args.instance or str(Path("instance").resolve())
    config["WORKBENCH_WARM_UP"] = True  # a server: load the workbench's tools ahead of edits
    config["LIVE_REPORT_BACKGROUND"] = True  # and make the live report as answers arrive
    if args.sessions_per_address is not None:
        if args.sessions_per_address < 0:
            raise ValueError(f"--sessions-per-address {args.sessions_per_address} is not "
                             "valid; expected 0 (no limit) or more")
        config["NEW_SESSIONS_PER_ADDRESS"] = args.sessions_per_address
    server = chosen_server(args.server)
    announce = partial(_announce, server_description(args.server))
    if server == "granian":
        # the granian extra, optional
        from study_server.serving.granian_serve import serve_granian
        from study_server.serving.listen import DEFAULT_GRANIAN_THREADS

        threads = DEFAULT_GRANIAN_THREADS if args.threads is None else args.threads
        serve_granian(config, args.host, args.port, threads, announce=announce,
                      trusted_proxy=args.trusted_proxy)
        return 0
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from study_server.app import create_app
    from study_server.serving.listen import DEFAULT_THREADS
    from study_server.serving.waitress_serve import serve

    app = create_app(config)
    threads = DEFAULT_THREADS if args.threads is None else args.threads
    serve(app, args.host, args.port, threads, announce=announce,
          trusted_proxy=args.trusted_proxy)
    return 0


def _serve(args: argparse.Namespace) -> int:
    config = {"DESIGN": args.config}
    if args.db:
        # the storage layer (SQLAlchemy) loaded when the command runs: quixote --help stays
        # fast; checked before anything is made (the instance folder)
        from study_server.storage.db import check_sqlite_folder

        check_sqlite_folder(args.db)
        config["DATABASE_URL"] = args.db
    if args.replays:
        config["REPLAYS"] = args.replays
    return _run(args, config)


def _demo(args: argparse.Namespace) -> int:
    # the subcommand's own stage, loaded when it runs: quixote --help stays fast
    from quixote.cli import main
    from replays import MANIFEST_NAME

    instance = Path(args.instance or "instance").resolve()
    replays = Path(args.replays).resolve() if args.replays else instance / "replays"
    if not (replays / MANIFEST_NAME).is_file():
        print(f"making the replays in {replays} (quixote replays --out {replays})", flush=True)
        status = main(["replays", "--out", str(replays)])
        if status != 0:
            print(f"quixote demo: `quixote replays` failed (exit {status})", file=sys.stderr)
            return status
    args.instance = str(instance)
    return _run(args, {"REPLAYS": str(replays)})
