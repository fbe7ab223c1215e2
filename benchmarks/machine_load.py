"""The load average, as every benchmark prints it beside its figures."""

from __future__ import annotations

import os

__all__ = ["load_average"]


def load_average() -> str:
    """The 1-, 5- and 15-minute load averages, e.g. ``"0.12 0.30 0.25"``."""
    return " ".join(f"{x:.2f}" for x in os.getloadavg())
