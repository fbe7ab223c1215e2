"""The family of six tests (2 comparisons x 3 conditions), each with what a careful reviewer
asks for beside the paper's chi-square p-value.

Per comparison and condition, :func:`choice_tests` runs the paper's chi-square test against
uniform and adds the exact multinomial p-value, Cohen's w, Goodman's simultaneous 95%
intervals for the three shares, the Holm-corrected p-value over the family of six
chi-square tests, and the tests that match the claims (:mod:`analysis.directional`): the
exact binomial test among the decisive answers (Holm-corrected over its own family) and
the equivalence test. Cells without answers leave the family; :attr:`ChoiceTests.left_out`
names them. The result is an immutable :class:`ChoiceTests`, one :class:`ChoiceTest`
per cell, that becomes a DataFrame with :meth:`ChoiceTests.to_frame`.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis.answers_schema import CHOICES, CONDITIONS
from analysis.directional import DecisiveTest, EquivalenceTest, decisive_test, equivalence_test
from analysis.exact_multinomial import can_enumerate, exact_multinomial_pvalue
from analysis.goodness_of_fit import ChiSquareResult, chisquare_uniform, cohens_w
from analysis.intervals import ShareInterval, goodman_intervals
from analysis.tables import check_counts, comparisons_of
from analysis.uniform_pvalue import uniform_test_of

__all__ = ["ChoiceTest", "ChoiceTests", "choice_tests", "holm_adjust", "holm_adjusted"]


@dataclass(frozen=True)
class ChoiceTest:
    """The tests of one comparison under one condition."""

    comparison: str
    """The agent Quixote was compared against: ``baseline`` or ``human``."""
    condition: str
    """``C1``, ``C2`` or ``C3``."""
    chisquare: ChiSquareResult
    """The paper's test: chi-square goodness of fit against uniform."""
    exact_pvalue: float | None
    """The exact multinomial p-value (outcomes ordered by probability); ``None`` for a cell
    too large to enumerate (:func:`analysis.exact_multinomial.can_enumerate`), whose
    chi-square p-value is read."""
    cohens_w: float
    """Effect size of the departure from uniform."""
    intervals: tuple[ShareInterval, ...]
    """Goodman's simultaneous intervals for the Quixote, other and both shares."""
    holm_pvalue: float
    """The chi-square p-value, Holm-corrected over the family of tests it was run with."""
    decisive: DecisiveTest
    """The exact binomial test of Quixote against the other agent, ``both`` set aside."""
    decisive_holm_pvalue: float | None
    """The decisive p-value, Holm-corrected over the family's decisive tests."""
    equivalence: EquivalenceTest
    """The equivalence test (TOST) of an even split of the decisive answers."""

    @property
    def uniform_test(self) -> str:
        """Which p-value of departure from uniform the report reads: ``exact`` when the
        expected count per answer is under 5, else ``chisquare``
        (:func:`analysis.uniform_pvalue.uniform_test_of`, which the power plan reads too)."""
        return uniform_test_of(self.chisquare.n, len(self.chisquare.observed))

    @property
    def small_sample(self) -> bool:
        """Whether the expected count per answer is under 5 (read the exact p-value)."""
        return self.uniform_test == "exact"

    @property
    def uniform_pvalue(self) -> float:
        """The p-value of departure from uniform the report reads: the exact one when the
        expected counts are small, else the paper's chi-square one."""
        if self.small_sample and self.exact_pvalue is not None:
            return self.exact_pvalue
        return self.chisquare.pvalue

    @property
    def enumerated(self) -> bool:
        """Whether the exact p-value was computed (the cell is small enough to enumerate)."""
        return self.exact_pvalue is not None

    @property
    def counts(self) -> dict[str, int]:
        """Answers per choice: ``{"quixote": ..., "other": ..., "both": ...}``."""
        return dict(zip(CHOICES, self.chisquare.observed, strict=True))

    @property
    def leaning(self) -> str | None:
        """The choice with the most answers, or ``None`` when two or more tie for most."""
        observed = self.chisquare.observed
        top = max(observed)
        if observed.count(top) > 1:
            return None
        return CHOICES[observed.index(top)]

    def row(self) -> dict[str, object]:
        """This test as one flat record (the columns of :meth:`ChoiceTests.to_frame`)."""
        record: dict[str, object] = {"comparison": self.comparison, "condition": self.condition,
                                     "n": self.chisquare.n}
        record.update(self.counts)
        record.update(statistic=self.chisquare.statistic, dof=self.chisquare.dof,
                      pvalue=self.chisquare.pvalue, holm_pvalue=self.holm_pvalue,
                      exact_pvalue=self.exact_pvalue, uniform_test=self.uniform_test,
                      uniform_pvalue=self.uniform_pvalue, cohens_w=self.cohens_w,
                      expected=self.chisquare.expected[0],
                      decisive_pvalue=self.decisive.pvalue,
                      decisive_holm_pvalue=self.decisive_holm_pvalue,
                      equivalence_margin=self.equivalence.margin,
                      equivalence_pvalue=self.equivalence.pvalue)
        for interval in self.intervals:
            record[f"{interval.category}_share"] = interval.share
            record[f"{interval.category}_low"] = interval.low
            record[f"{interval.category}_high"] = interval.high
        return record

    def to_json(self) -> dict[str, object]:
        """The JSON record of ``quixote analyze --json`` (SPEC section 9, plus extra fields)."""
        return {
            "comparison": self.comparison, "condition": self.condition, "counts": self.counts,
            "statistic": self.chisquare.statistic, "pvalue": self.chisquare.pvalue,
            "dof": self.chisquare.dof, "n": self.chisquare.n,
            "holm_pvalue": self.holm_pvalue, "exact_pvalue": self.exact_pvalue,
            "uniform_test": self.uniform_test, "uniform_pvalue": self.uniform_pvalue,
            "cohens_w": self.cohens_w,
            "decisive": {"quixote": self.decisive.quixote, "other": self.decisive.other,
                         "pvalue": self.decisive.pvalue,
                         "holm_pvalue": self.decisive_holm_pvalue},
            "equivalence": {"margin": self.equivalence.margin,
                            "pvalue": self.equivalence.pvalue},
            "intervals": {i.category: {"share": i.share, "low": i.low, "high": i.high}
                          for i in self.intervals},
        }


@dataclass(frozen=True)
class ChoiceTests:
    """The family of tests, in comparison then condition order."""

    tests: tuple[ChoiceTest, ...]
    confidence: float
    """The simultaneous confidence level of the intervals."""
    left_out: tuple[tuple[str, str], ...] = ()
    """``(comparison, condition)`` cells with no answers, left out of the family."""

    def __iter__(self) -> Iterator[ChoiceTest]:
        return iter(self.tests)

    def __len__(self) -> int:
        return len(self.tests)

    def get(self, comparison: str, condition: str) -> ChoiceTest:
        """The test of one comparison and condition."""
        for test in self.tests:
            if (test.comparison, test.condition) == (comparison, condition):
                return test
        raise KeyError(f"no test for comparison {comparison!r}, condition {condition!r}")

    def to_frame(self) -> pd.DataFrame:
        """One row per test; see :meth:`ChoiceTest.row` for the columns."""
        return pd.DataFrame([test.row() for test in self.tests])


def holm_adjust(pvalues: Sequence[float]) -> tuple[float, ...]:
    """Holm's step-down adjusted p-values, in the order given.

    The i-th smallest p-value (from 0) is multiplied by (m - i), made non-decreasing along
    the sorted order and capped at 1 (:func:`holm_adjusted`).

    Examples
    --------
    >>> [round(p, 6) for p in holm_adjust([0.01, 0.04, 0.03])]
    [0.03, 0.06, 0.06]
    """
    values = np.asarray(pvalues, dtype=float)
    if values.ndim != 1 or np.any(~np.isfinite(values)) or np.any((values < 0) | (values > 1)):
        raise ValueError(f"expected p-values between 0 and 1, got {pvalues!r}")
    return tuple(float(p) for p in holm_adjusted(values))


def holm_adjusted(pvalues: np.ndarray) -> np.ndarray:
    """Holm's adjusted p-values along the last axis, each row one family (a simulated
    study's claims, say); Holm at level alpha rejects exactly where the adjusted p-value is
    at most alpha. The procedure itself, written once (:func:`holm_adjust` checks its input
    and calls it).

    Examples
    --------
    >>> holm_adjusted(np.array([[0.01, 0.04, 0.03], [0.5, 0.01, 0.02]])).round(6).tolist()
    [[0.03, 0.06, 0.06], [0.5, 0.03, 0.04]]
    """
    values = np.asarray(pvalues, dtype=float)
    m = values.shape[-1]
    order = np.argsort(values, axis=-1, kind="stable")
    ordered = np.take_along_axis(values, order, axis=-1)
    stepped = np.minimum(np.maximum.accumulate(ordered * (m - np.arange(m)), axis=-1), 1.0)
    adjusted = np.empty_like(stepped)
    np.put_along_axis(adjusted, order, stepped, axis=-1)
    return adjusted


def choice_tests(counts: pd.DataFrame, confidence: float = 0.95,
                 equivalence_margin: float = 0.15) -> ChoiceTests:
    """Run the family of tests on a tidy counts frame (:mod:`analysis.tables`).

    Cells with no answers are left out of the family (nothing to test) and listed in
    :attr:`ChoiceTests.left_out`; a warning is issued for any cell whose expected count is
    under 5.

    Examples
    --------
    >>> from analysis.paper import paper_counts
    >>> tests = choice_tests(paper_counts())
    >>> f"{tests.get('human', 'C2').chisquare.pvalue:.3g}"
    '0.0478'
    """
    counts = check_counts(counts)
    cells = []
    left_out = []
    for comparison in comparisons_of(counts):
        for condition in CONDITIONS:
            cell = counts[(counts["comparison"] == comparison)
                          & (counts["condition"] == condition)].set_index("choice")["count"]
            observed = [int(cell[choice]) for choice in CHOICES]
            if sum(observed) > 0:
                cells.append((comparison, condition, observed))
            else:
                left_out.append((comparison, condition))
    results = [chisquare_uniform(observed) for _, _, observed in cells]
    holm = holm_adjust([r.pvalue for r in results])
    decisive = [decisive_test(observed[0], observed[1]) for _, _, observed in cells]
    tested = [d.pvalue for d in decisive if d.pvalue is not None]
    adjusted_decisive = iter(holm_adjust(tested) if tested else ())
    decisive_holm = [None if d.pvalue is None else next(adjusted_decisive) for d in decisive]
    tests = tuple(
        ChoiceTest(comparison=comparison, condition=condition, chisquare=result,
                   exact_pvalue=(exact_multinomial_pvalue(observed)
                                 if can_enumerate(sum(observed), len(observed)) else None),
                   cohens_w=cohens_w(observed),
                   intervals=goodman_intervals(observed, CHOICES, confidence),
                   holm_pvalue=adjusted, decisive=binomial, decisive_holm_pvalue=binomial_holm,
                   equivalence=equivalence_test(observed[0], observed[1], equivalence_margin))
        for (comparison, condition, observed), result, adjusted, binomial, binomial_holm
        in zip(cells, results, holm, decisive, decisive_holm, strict=True))
    return ChoiceTests(tests=tests, confidence=float(confidence), left_out=tuple(left_out))
