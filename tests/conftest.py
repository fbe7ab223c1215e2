"""Fixtures shared by the whole suite."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from agents.world_map import load_map  # noqa: E402
from agents.world_tables import compile_world  # noqa: E402


@pytest.fixture(scope="session")
def world():
    """The default map (the paper's layout)."""
    return load_map()


@pytest.fixture(scope="session")
def world_tables(world):
    """The default world compiled to tables."""
    return compile_world(world)
