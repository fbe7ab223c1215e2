"""Models whose weights come inside a registry package: the version pinned, every file checked.

A model package is trusted only as far as its files are the ones the project measured: its
installed version must be the pinned one, and each listed file must have its recorded
SHA-256. :func:`check_pinned_model` refuses anything else with a ValueError that says how to
install the right one.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path

__all__ = ["check_pinned_model"]


def check_pinned_model(distribution: str, version: str, root: Path,
                       files_sha256: Mapping[str, str], extra: str) -> None:
    """Refuse the installed ``distribution`` unless it is ``version`` and every file of
    ``files_sha256`` (paths relative to ``root``) has its SHA-256; ``extra`` is the project's
    optional extra that installs it."""
    installed = metadata.version(distribution)
    if installed != version:
        raise ValueError(f"{distribution} {installed} is installed; expected {version} "
                         f"(pip install 'quixote-study[{extra}]')")
    for relative, expected in files_sha256.items():
        path = root / relative
        digest = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None
        if digest != expected:
            raise ValueError(f"{distribution}'s file {relative} has SHA-256 {digest}, "
                             f"expected {expected}: reinstall {distribution}=={version}")
