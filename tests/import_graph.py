"""The import graph of some of the project's packages, drawn from the code with :mod:`ast`.

Every import counts: at module level, inside functions, under ``if TYPE_CHECKING:``, and
the dynamic ones (``import_module("...")``; an f-string such as
``f"study_server.phases.{name}.routes"`` counts as an edge to every module it can name, so
a registry's imports are edges too). Importing ``a.b.c`` runs ``a`` and ``a.b`` first, so
those are edges as well (except a module's own packages, which are already running when it
is imported). Only modules of the packages read are nodes.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

__all__ = ["ImportGraph"]

ROOT = Path(__file__).resolve().parents[1]
_IMPORTERS = {"import_module", "__import__"}


def _ancestors(name: str) -> set[str]:
    parts = name.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))}


class ImportGraph:
    """Modules of ``packages`` (``"study_server"``, ``"agents"``) and what each imports."""

    def __init__(self, *packages: str, root: Path = ROOT) -> None:
        self.root = root
        self.modules: dict[str, Path] = {}
        for package in packages:
            for path in sorted((root / package).rglob("*.py")):
                parts = list(path.relative_to(root).with_suffix("").parts)
                if parts[-1] == "__init__":
                    parts.pop()
                self.modules[".".join(parts)] = path
        self.edges: dict[str, set[str]] = {m: self._imports(m) for m in self.modules}

    def is_package(self, name: str) -> bool:
        """Whether ``name`` is a package (an ``__init__.py``)."""
        return self.modules[name].name == "__init__.py"

    def package_of(self, name: str) -> str:
        """The package ``name`` is (a package) or lies in (a module)."""
        return name if self.is_package(name) else name.rpartition(".")[0]

    def tree(self, name: str) -> ast.Module:
        """The module's syntax tree."""
        return ast.parse(self.modules[name].read_text("utf-8"), str(self.modules[name]))

    def _dynamic_pattern(self, node: ast.expr, module: str) -> re.Pattern | None:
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
                pattern += re.escape(self.package_of(module))
            else:
                pattern += r"[A-Za-z0-9_]+"  # one dotted part: any module it can name
        return re.compile(pattern)

    def named(self, module: str) -> set[str]:
        """Every dotted name ``module`` imports, whether or not it is one of the graph's."""
        named: set[str] = set()
        for node in ast.walk(self.tree(module)):
            if isinstance(node, ast.Import):
                named.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = self.package_of(module).split(".")
                    base = base[:len(base) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                named.add(target)
                named.update(f"{target}.{alias.name}" for alias in node.names)
            elif isinstance(node, ast.Call) and node.args and (
                    (isinstance(node.func, ast.Name) and node.func.id in _IMPORTERS)
                    or (isinstance(node.func, ast.Attribute)
                        and node.func.attr in _IMPORTERS)):
                pattern = self._dynamic_pattern(node.args[0], module)
                if pattern is not None:
                    named.update(m for m in self.modules if pattern.fullmatch(m))
        return named

    def _imports(self, module: str) -> set[str]:
        edges = set()
        for target in self.named(module):
            for name in (target, *_ancestors(target)):
                if (name in self.modules and name != module
                        and name not in _ancestors(module)):
                    edges.add(name)
        return edges

    def reachable(self, start: str) -> dict[str, str | None]:
        """Every module reachable from ``start``, each with the module it was reached from."""
        came_from: dict[str, str | None] = {start: None}
        stack = [start]
        while stack:
            current = stack.pop()
            for target in sorted(self.edges[current]):
                if target not in came_from:
                    came_from[target] = current
                    stack.append(target)
        return came_from

    @staticmethod
    def path(came_from: dict[str, str | None], end: str) -> list[str]:
        """The way :meth:`reachable` found to ``end``, from its start."""
        path = [end]
        while came_from[path[-1]] is not None:
            path.append(came_from[path[-1]])
        return path[::-1]

    def cycles(self, package: str) -> list[str]:
        """One cycle through each module of ``package`` that lies on one, as text."""
        found, seen = [], set()
        for module in sorted(m for m in self.modules if m.split(".")[0] == package):
            if module in seen:
                continue
            for target in sorted(self.edges[module]):
                came_from = self.reachable(target)
                if module in came_from:
                    cycle = [module, *self.path(came_from, module)]
                    seen.update(cycle)
                    found.append(" -> ".join(cycle))
                    break
        return found
