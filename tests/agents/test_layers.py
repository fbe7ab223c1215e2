"""The agents' imports point one way: the import graph of ``agents/`` (every import counts:
see ``tests/import_graph.py``) has no cycle, and nothing in ``agents`` imports the packages
above it in the pipeline (replays, the study server, the analysis, the ``quixote`` command).

A module may import inside a function only to put off a cost: an optional extra (spaCy,
torch, GloVe, Dask, granian) or a heavy import a command does not always need (matplotlib, a
subcommand's stage). Each such import says why, in a comment on its line or just above it.
"""

from __future__ import annotations

import ast

import pytest
from import_graph import ImportGraph

ABOVE = ("replays", "study_server", "analysis", "quixote")
"""The packages that stand above ``agents`` in the pipeline."""
IMPORTS = ImportGraph("agents", *ABOVE)
AGENTS = sorted(m for m in IMPORTS.modules if m.split(".")[0] == "agents")


def test_the_graph_is_read_from_the_code():
    assert "agents.story_learning.cli" in IMPORTS.reachable("agents.cli")  # inside a function
    assert "agents.world_file" in IMPORTS.edges["agents.world_check"]


def test_there_is_no_import_cycle_in_agents():
    cycles = IMPORTS.cycles("agents")
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


@pytest.mark.parametrize("above", ABOVE)
def test_agents_imports_nothing_above_it(above):
    found = [f"{m} -> {t}" for m in AGENTS for t in sorted(IMPORTS.edges[m])
             if t.split(".")[0] == above]
    named = [f"{m} -> {n}" for m in AGENTS for n in sorted(IMPORTS.named(m))
             if n.split(".")[0] == above]
    assert not found and not named, f"agents imports {above}:\n" + "\n".join(found + named)


def _function_imports(graph: ImportGraph, module: str):
    """Each import inside a function of ``module``: (line, whether a comment gives a reason
    on its line, on another of its block of imports, or on the line above the block)."""
    lines = graph.modules[module].read_text("utf-8").splitlines()
    for function in ast.walk(graph.tree(module)):
        if not isinstance(function, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        for statements in _bodies(function):
            block: list[ast.stmt] = []
            for statement in [*statements, None]:
                if isinstance(statement, ast.Import | ast.ImportFrom):
                    block.append(statement)
                    continue
                if block:
                    said = lines[block[0].lineno - 2:block[-1].end_lineno]
                    reason = any("#" in line for line in said)
                    yield from ((s.lineno, reason) for s in block)
                block = []


def _bodies(function: ast.AST):
    """Every list of statements inside ``function`` (its body, an ``if``'s, a ``try``'s)."""
    for node in ast.walk(function):
        for name in ("body", "orelse", "finalbody"):
            statements = getattr(node, name, None)
            if statements and isinstance(statements, list) and isinstance(statements[0],
                                                                           ast.stmt):
                yield statements


@pytest.mark.parametrize("package", ["agents", "study_server"])
def test_every_import_inside_a_function_says_why(package):
    graph = IMPORTS if package == "agents" else ImportGraph(package)
    unexplained = [f"{graph.modules[m].relative_to(graph.root)}:{line}"
                   for m in sorted(graph.modules) if m.split(".")[0] == package
                   for line, reason in _function_imports(graph, m) if not reason]
    assert not unexplained, ("imports inside functions without a reason:\n"
                             + "\n".join(unexplained))
