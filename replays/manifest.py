"""The manifest of a replay folder, which the study server reads.

``{"format": "quixote-replay-manifest", "version": 1, "replays": [{"agent": "quixote",
"condition": "C1", "file": "quixote-C1.json", "sha256": "<hex of the file bytes>"}, ...]}``,
described by ``replays/manifest.schema.json``.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from replays.replay_format import loads_replay, read_schema

__all__ = [
    "MANIFEST_FORMAT",
    "MANIFEST_NAME",
    "MANIFEST_VERSION",
    "load_manifest",
    "manifest_entry",
    "manifest_replays",
    "write_manifest",
]

MANIFEST_FORMAT = "quixote-replay-manifest"
MANIFEST_VERSION = 1
MANIFEST_NAME = "manifest.json"


def manifest_entry(agent: str, condition: str, file_name: str, data: bytes) -> dict[str, str]:
    """One manifest line: who, which condition, the file's name and the hash of its bytes."""
    return {"agent": agent, "condition": condition, "file": file_name,
            "sha256": hashlib.sha256(data).hexdigest()}


def write_manifest(entries: list[dict[str, str]], out_dir: str | Path) -> dict[str, Any]:
    """Write ``manifest.json`` into ``out_dir`` and return it."""
    manifest = {"format": MANIFEST_FORMAT, "version": MANIFEST_VERSION, "replays": entries}
    _check(manifest, MANIFEST_NAME)
    (Path(out_dir) / MANIFEST_NAME).write_text(json.dumps(manifest, indent=1) + "\n",
                                               encoding="utf-8")
    return manifest


def _check(manifest: Any, source: str) -> None:
    from jsonschema import Draft202012Validator

    errors = list(Draft202012Validator(read_schema("manifest.schema.json")).iter_errors(manifest))
    if errors:
        error = errors[0]
        field = ".".join(map(str, error.absolute_path)) or "(top level)"
        raise ValueError(f"{source}: field {field!r}: {error.message}")
    seen = set()
    for entry in manifest["replays"]:
        key = (entry["agent"], entry["condition"])
        if key in seen:
            raise ValueError(f"{source}: {key[0]} under {key[1]} is listed twice; "
                             "expected one replay per agent and condition")
        seen.add(key)


def load_manifest(path: str | Path, *, check_files: bool = True) -> dict[str, Any]:
    """Read a manifest; with ``check_files``, every replay's hash and contents are checked too."""
    manifest, _ = _read(path, check_files)
    return manifest


def manifest_replays(path: str | Path) -> list[tuple[dict[str, str], dict[str, Any]]]:
    """Every replay a manifest lists, checked, as ``(entry, replay)`` pairs: the hash of its bytes, its validity (:func:`~replays.replay_format.load_replay`,
    which re-simulates it) and its agent and condition against the entry."""
    _, replays = _read(path, True)
    return replays


def _read(path: str | Path, check_files: bool):
    path = Path(path)
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not JSON ({error.msg}, line {error.lineno})") from None
    _check(manifest, str(path))
    replays = []
    for entry in manifest["replays"] if check_files else ():
        replay_path = path.parent / entry["file"]
        if replay_path.resolve().parent != path.parent.resolve():
            raise ValueError(f"{path}: file {entry['file']!r} is outside the manifest's folder")
        data = replay_path.read_bytes()
        digest = hashlib.sha256(data).hexdigest()
        if digest != entry["sha256"]:
            raise ValueError(f"{replay_path}: sha256 {digest} differs from the manifest's "
                             f"{entry['sha256']}; the file changed after it was listed")
        replay = loads_replay(data, replay_path)  # the bytes hashed, not a second read
        metadata = replay["metadata"]
        if (metadata["agent"], metadata["condition"]) != (entry["agent"], entry["condition"]):
            raise ValueError(
                f"{replay_path}: holds {metadata['agent']} under {metadata['condition']}, "
                f"but the manifest lists {entry['agent']} under {entry['condition']}")
        replays.append((entry, replay))
    return manifest, replays
