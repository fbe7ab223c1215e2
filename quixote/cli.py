"""The ``quixote`` command line.

Each package of the pipeline contributes its subcommands through a ``register(subparsers)``
function in its own ``cli`` module; this module only gathers them, in pipeline order. Heavy
imports happen inside the subcommands, so ``quixote --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from agents.package_version import package_version

# Pipeline order: world and agents, then replays, the study, and the analysis.
SUBCOMMAND_MODULES = ("agents.cli", "replays.cli", "study_server.cli", "study_server.phases.play.cli",
                      "study_server.workbench.cli", "analysis.cli")


def build_parser() -> argparse.ArgumentParser:
    """Return the parser with every package's subcommands registered."""
    parser = argparse.ArgumentParser(
        prog="quixote",
        description="Quixote Study: train agents from stories and test them with people.",
    )
    parser.add_argument("--version", action="version", version=f"quixote-study {package_version()}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module_name in SUBCOMMAND_MODULES:
        importlib.import_module(module_name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = int(args.handler(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return code
    except BrokenPipeError:
        # The reader went away (``quixote world | head -1``): stop quietly, as cat does.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except (ValueError, FileNotFoundError) as error:
        print(f"quixote {args.command}: error: {error}", file=sys.stderr)
        return 2
    except OSError as error:  # a folder given for a file, a file that cannot be read
        print(f"quixote {args.command}: error: {_os_error_text(error)}", file=sys.stderr)
        return 2


def _os_error_text(error: OSError) -> str:
    """One line naming the file: ``tmp/x: is a folder; expected a file``."""
    if isinstance(error, IsADirectoryError):
        return f"{error.filename}: is a folder; expected a file"
    if isinstance(error, NotADirectoryError):
        return f"{error.filename}: a file stands where a folder is expected"
    if error.filename is not None:
        return f"{error.filename}: {error.strerror or error}"
    return str(error)


if __name__ == "__main__":
    raise SystemExit(main())
