"""The environment is the one the project pinned: every dependency of every extra is named in
``constraints.txt`` (written by ``scripts/lock``), and each installed package it names has
the version it names. ``scripts/test`` installs with ``-c constraints.txt``, so a fresh clone
runs the tests on what they last passed with."""

from __future__ import annotations

import re
import tomllib
from importlib import metadata
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]


def _pins() -> dict[str, Version]:
    pins = {}
    for number, line in enumerate((ROOT / "constraints.txt").read_text("utf-8").splitlines(), 1):
        line = line.split("#")[0].strip()
        if not line:
            continue
        match = re.fullmatch(r"([A-Za-z0-9_.\-]+)==([^\s;]+)", line)
        assert match, f"constraints.txt, line {number}: expected NAME==VERSION, got {line!r}"
        pins[canonicalize_name(match.group(1))] = Version(match.group(2))
    return pins


def test_every_dependency_of_every_extra_is_pinned():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["project"]
    wanted = [*project["dependencies"],
              *(r for extra in project["optional-dependencies"].values() for r in extra)]
    pins = _pins()
    unpinned = sorted({canonicalize_name(Requirement(r).name) for r in wanted} - set(pins))
    assert not unpinned, f"not in constraints.txt (run scripts/lock): {unpinned}"


def test_each_installed_package_has_the_pinned_version():
    pins = _pins()
    differ = []
    for dist in metadata.distributions():
        name = canonicalize_name(dist.metadata["Name"])
        if name in pins and Version(Version(dist.version).base_version) != pins[name] \
                and Version(dist.version) != pins[name]:
            differ.append(f"{name} {dist.version} (pinned {pins[name]})")
    assert not differ, f"installed versions differ from constraints.txt: {differ}"
