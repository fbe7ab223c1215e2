"""Fixtures shared by the whole suite."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import os  # noqa: E402

import pytest  # noqa: E402

from agents.world_map import load_map  # noqa: E402
from agents.world_tables import compile_world  # noqa: E402


def pytest_collection_modifyitems(items):
    """The modules with a long-running test (marked ``slow``) first, each module's tests in
    their own order: the test command's two workers take whole modules in this order as they
    come free, and a long one taken last would leave one worker running it alone."""
    slow = {item.path for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.path not in slow)


@pytest.fixture(scope="session")
def world():
    """The default map (the paper's layout)."""
    return load_map()


@pytest.fixture(scope="session")
def world_tables(world):
    """The default world compiled to tables."""
    return compile_world(world)


CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]


@pytest.fixture(scope="session")
def browser():
    """Debian's headless chromium through Playwright, one for the whole run."""
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"{CHROMIUM} is missing: the browser tests need Debian's chromium "
                    "(sudo apt-get install -y chromium; scripts/test installs it as root)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        instance = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield instance
        instance.close()
