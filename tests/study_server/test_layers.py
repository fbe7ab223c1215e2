"""The study server's layers point one way: the import graph of ``study_server/``, drawn
from the code with :mod:`ast`, has no cycle, and nothing reachable from storage or from the
design reaches a route.

Every import counts (``tests/import_graph.py`` reads them): at module level, inside
functions, under ``if TYPE_CHECKING:``, and the dynamic ones (an f-string such as
``f"study_server.phases.{name}.routes"`` counts as an edge to every module it can name, so
the phase registry's imports are edges too), and importing ``a.b.c`` runs ``a`` and
``a.b`` first.
"""

from __future__ import annotations

import ast

import pytest
from import_graph import ImportGraph

PACKAGE = "study_server"
LEAF = "study_server.journey_states"
"""The journey's states and the phase interface: imports nothing of the server."""
LAYER_PACKAGES = ("study_server.storage", "study_server.services", "study_server.routes",
                  "study_server.serving", "study_server.phases")

IMPORTS = ImportGraph(PACKAGE)
MODULES = IMPORTS.modules
GRAPH = IMPORTS.edges


def _makes(module: str, names: set[str]) -> bool:
    """Whether ``module`` calls one of ``names`` at its top level (a Blueprint, a Table)."""
    for node in ast.walk(IMPORTS.tree(module)):
        if isinstance(node, ast.Call):
            func = node.func
            called = func.id if isinstance(func, ast.Name) else getattr(func, "attr", None)
            if called in names:
                return True
    return False


def _is_routes(module: str) -> bool:
    return "routes" in module.split(".")


def _is_storage(module: str) -> bool:
    return "storage" in module.split(".")


ROUTES = {m for m in MODULES if _is_routes(m) or _makes(m, {"Blueprint"})}
STORAGE = {m for m in MODULES if _is_storage(m) or _makes(m, {"Table"})}
DESIGN = {m for m in MODULES if m == "study_server.design"}


def test_the_graph_is_read_from_the_code():
    assert "study_server.app" in MODULES
    assert any(GRAPH.values()), "no import found: the reader is broken"
    assert "study_server.app" in IMPORTS.reachable("study_server.cli")  # imported in a function


@pytest.mark.parametrize("package", LAYER_PACKAGES)
def test_the_folders_say_what_each_module_is(package):
    assert package in MODULES and IMPORTS.is_package(package), f"no package {package}"


def test_the_leaf_imports_nothing_of_the_server():
    assert LEAF in MODULES, f"no module {LEAF}"
    assert GRAPH[LEAF] == set(), f"{LEAF} imports {sorted(GRAPH[LEAF])}"


def test_every_blueprint_is_made_in_a_routes_module_and_every_table_in_storage():
    blueprints = sorted(m for m in MODULES if _makes(m, {"Blueprint"}))
    tables = sorted(m for m in MODULES if _makes(m, {"Table"}))
    assert blueprints and tables
    assert [m for m in blueprints if not _is_routes(m)] == []
    assert [m for m in tables if not _is_storage(m)] == []


def test_there_is_no_import_cycle_in_the_study_server():
    cycles = IMPORTS.cycles(PACKAGE)
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_neither_storage_nor_the_design_reaches_a_route():
    assert STORAGE and DESIGN and ROUTES
    found = []
    for start in sorted(STORAGE | DESIGN):
        came_from = IMPORTS.reachable(start)
        found += [" -> ".join(IMPORTS.path(came_from, route)) for route in sorted(ROUTES & set(came_from))]
    assert not found, "storage or design code reaches routes:\n" + "\n".join(found[:20])
