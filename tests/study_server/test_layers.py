"""The study server's layers point one way: the import graph of ``study_server/``, drawn
from the code with :mod:`ast`, has no cycle, and nothing reachable from storage or from the
design reaches a route.

Every import counts: at module level, inside functions, under ``if TYPE_CHECKING:``, and
the dynamic ones (``import_module("...")``; an f-string such as
``f"study_server.phases.{name}.routes"`` counts as an edge to every module it can name, so
the phase registry's imports are edges too). Importing ``a.b.c`` runs ``a`` and ``a.b``
first, so those are edges as well (except a module's own packages, which are already
running when it is imported).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = "study_server"
LEAF = "study_server.journey_states"
"""The journey's states and the phase interface: imports nothing of the server."""
LAYER_PACKAGES = ("study_server.storage", "study_server.services", "study_server.routes",
                  "study_server.serving", "study_server.phases")
_IMPORTERS = {"import_module", "__import__"}


def _modules() -> dict[str, Path]:
    found = {}
    for path in sorted((ROOT / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _package_of(name: str) -> str:
    return name if _is_package(name) else name.rpartition(".")[0]


def _ancestors(name: str) -> set[str]:
    parts = name.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))}


def _dynamic_pattern(node: ast.expr, module: str) -> re.Pattern | None:
    """The modules an ``import_module`` argument can name, as a pattern (None: unknown)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return re.compile(re.escape(node.value))
    if not isinstance(node, ast.JoinedStr):
        return None
    pattern = ""
    for part in node.values:
        if isinstance(part, ast.Constant):
            pattern += re.escape(str(part.value))
        elif isinstance(part.value, ast.Name) and part.value.id == "__name__":
            pattern += re.escape(module)
        elif isinstance(part.value, ast.Name) and part.value.id == "__package__":
            pattern += re.escape(_package_of(module))
        else:
            pattern += r"[A-Za-z0-9_]+"  # one dotted part: any module it can name
    return re.compile(pattern)


def _imports(module: str) -> set[str]:
    """Every study_server module that importing (or running) ``module`` may import."""
    tree = ast.parse(MODULES[module].read_text("utf-8"), str(MODULES[module]))
    named: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            named.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package_of(module).split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            named.add(target)
            named.update(f"{target}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Call) and node.args and (
                (isinstance(node.func, ast.Name) and node.func.id in _IMPORTERS)
                or (isinstance(node.func, ast.Attribute) and node.func.attr in _IMPORTERS)):
            pattern = _dynamic_pattern(node.args[0], module)
            if pattern is not None:
                named.update(m for m in MODULES if pattern.fullmatch(m))
    edges = set()
    for target in named:
        for name in (target, *_ancestors(target)):
            if name in MODULES and name != module and name not in _ancestors(module):
                edges.add(name)
    return edges


GRAPH = {module: _imports(module) for module in MODULES}


def _reachable(start: str) -> dict[str, str | None]:
    """Every module reachable from ``start``, each with the module it was reached from."""
    came_from: dict[str, str | None] = {start: None}
    stack = [start]
    while stack:
        current = stack.pop()
        for target in sorted(GRAPH[current]):
            if target not in came_from:
                came_from[target] = current
                stack.append(target)
    return came_from


def _path(came_from: dict[str, str | None], end: str) -> list[str]:
    path = [end]
    while came_from[path[-1]] is not None:
        path.append(came_from[path[-1]])
    return path[::-1]


def _makes(module: str, names: set[str]) -> bool:
    """Whether ``module`` calls one of ``names`` at its top level (a Blueprint, a Table)."""
    tree = ast.parse(MODULES[module].read_text("utf-8"))
    for node in ast.walk(tree):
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
    assert "study_server.app" in _reachable("study_server.cli")  # imported in a function


@pytest.mark.parametrize("package", LAYER_PACKAGES)
def test_the_folders_say_what_each_module_is(package):
    assert package in MODULES and _is_package(package), f"no package {package}"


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
    cycles, seen = [], set()
    for module in sorted(MODULES):
        if module in seen:
            continue
        for target in sorted(GRAPH[module]):
            came_from = _reachable(target)
            if module in came_from:
                cycle = [module, *_path(came_from, module)]
                seen.update(cycle)
                cycles.append(" -> ".join(cycle))
                break
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_neither_storage_nor_the_design_reaches_a_route():
    assert STORAGE and DESIGN and ROUTES
    found = []
    for start in sorted(STORAGE | DESIGN):
        came_from = _reachable(start)
        found += [" -> ".join(_path(came_from, route)) for route in sorted(ROUTES & set(came_from))]
    assert not found, "storage or design code reaches routes:\n" + "\n".join(found[:20])
