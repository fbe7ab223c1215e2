"""The paper's own study data, shipped with the package in ``analysis/data/``.

- ``paper_counts.csv``: Tables 2 and 3 of the paper (section 5.3) as tidy counts.
- ``paper_reported.json``: what the paper states beside them: Table 1 as printed, 83 users,
  199 evaluations, and the chi-square p-values the analysis must reproduce.

The paper reports counts only, so which replay was shown first is unknown and the order-effect
check cannot be run on its data.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from importlib import resources
from types import MappingProxyType
from typing import Any

import pandas as pd

from analysis.tables import check_counts

__all__ = ["PaperReport", "paper_counts", "paper_reported"]


@dataclass(frozen=True)
class PaperReport:
    """The figures the paper states about its study, beside its Tables 2 and 3."""

    source: str
    """The paper and section the figures come from."""
    participants: int
    """Users who took part (83)."""
    evaluations: int
    """Answers they gave (199)."""
    table1_responses: MappingProxyType
    """Table 1 as printed: comparison -> condition -> responses."""
    chisquare_pvalues: MappingProxyType
    """comparison -> condition -> chi-square p-value against uniform (3 significant figures)."""
    significance_level: float
    """The level the paper tests at (0.05)."""


def _data_text(name: str) -> str:
    return resources.files("analysis").joinpath("data", name).read_text(encoding="utf-8")


def paper_counts() -> pd.DataFrame:
    """The paper's Tables 2 and 3 as a tidy counts frame (see :mod:`analysis.tables`).

    Examples
    --------
    >>> int(paper_counts()["count"].sum())
    199
    """
    raw = pd.read_csv(io.StringIO(_data_text("paper_counts.csv")), comment="#")
    return check_counts(raw)


def _frozen(mapping: dict[str, Any]) -> MappingProxyType:
    return MappingProxyType({k: _frozen(v) if isinstance(v, dict) else v
                             for k, v in mapping.items()})


def paper_reported() -> PaperReport:
    """What the paper states about its study (users, evaluations, Table 1, p-values).

    Examples
    --------
    >>> paper_reported().table1_responses["baseline"]["C2"]
    42
    """
    document = json.loads(_data_text("paper_reported.json"))
    return PaperReport(
        source=document["source"],
        participants=int(document["participants"]),
        evaluations=int(document["evaluations"]),
        table1_responses=_frozen(document["table1_responses"]),
        chisquare_pvalues=_frozen(document["chisquare_pvalues"]),
        significance_level=float(document["significance_level"]),
    )
