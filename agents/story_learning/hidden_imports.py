"""Importing a library without one of its optional dependencies, when that one is slow to
import and nothing of ours needs it.

Two libraries of the clustering import a large package only in case a caller hands them its
objects: thinc (under spaCy) imports torch to wrap PyTorch layers, which the pinned spaCy
model has none of (about 2 s); scikit-learn imports pandas in case it is given data frames,
which the clustering never gives it (about 0.4 s, of the 1.5 s scikit-learn's TF-IDF takes
to import). Both catch the ImportError and go on without it. ``stories learn`` is a one-shot
command that pays for every import before its first sentence, so it imports them with the
optional package hidden.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator

__all__ = ["imported_without"]


@contextlib.contextmanager
def imported_without(module: str) -> Iterator[None]:
    """Within the block, an import of ``module`` (a top-level package not imported yet)
    fails as if it were not installed; after it, ``module`` imports as usual. What the block
    imported keeps believing it absent. When ``module`` is already imported, nothing is
    hidden (there is nothing left to save)."""
    if "." in module:
        raise ValueError(f"{module!r} is not a top-level package")
    if module in sys.modules:
        yield
        return
    sys.modules[module] = None  # type: ignore[assignment] -- Python's "not importable"
    try:
        yield
    finally:
        if sys.modules.get(module, False) is None:
            del sys.modules[module]
