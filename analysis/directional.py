"""Tests that match the study's claims: which agent is judged more humanlike, and whether
two agents are judged as humanlike as each other.

The paper's chi-square test only says that the three answers (Quixote, the other agent,
both) are not equally common. A claim of direction ("Quixote is more humanlike than the
baseline") is a claim about the answers that chose one agent, the *decisive* answers:

- :func:`decisive_test`: the exact two-sided binomial test (scipy's ``binomtest``) of
  Quixote's wins against the other agent's among the decisive answers, ``both`` set aside.
  (At p = 1/2 the binomial probabilities of distinct outcomes differ by a factor of at
  least 1 + 1/n, so scipy's relative tolerance of 1e-7 for ties never merges two of them
  below n = 10^7.)
- :func:`equivalence_test`: "as humanlike as" cannot follow from a test that failed to
  reject. Two one-sided exact binomial tests (TOST) show instead that Quixote's share of
  the decisive answers lies within ``0.5 +- margin``; the p-value is the larger of the two
  one-sided ones. The margin is a setting (``analysis/data/analysis.toml``, default 0.15).
"""

from __future__ import annotations

from dataclasses import dataclass

from scipy import stats

__all__ = ["DecisiveTest", "EquivalenceTest", "decisive_test", "equivalence_test"]


@dataclass(frozen=True)
class DecisiveTest:
    """The exact binomial test of Quixote's wins among the decisive answers."""

    quixote: int
    """Answers that chose Quixote."""
    other: int
    """Answers that chose the other agent."""
    pvalue: float | None
    """Two-sided exact binomial p-value against an even split; ``None`` with no decisive
    answer."""

    @property
    def decisive(self) -> int:
        """Answers that chose one agent."""
        return self.quixote + self.other

    @property
    def favoured(self) -> str | None:
        """``quixote`` or ``other``: the agent chosen more often (``None`` on a tie)."""
        if self.quixote == self.other:
            return None
        return "quixote" if self.quixote > self.other else "other"


@dataclass(frozen=True)
class EquivalenceTest:
    """Two one-sided exact binomial tests that Quixote's decisive share is near one half."""

    margin: float
    """Equivalence holds when Quixote's share of the decisive answers is in 0.5 +- margin."""
    pvalue: float | None
    """The larger one-sided p-value; ``None`` with no decisive answer."""


def _check_counts(quixote: int, other: int) -> None:
    for name, value in (("quixote", quixote), ("other", other)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f"{name} wins must be a non-negative whole number, got {value!r}")


def decisive_test(quixote: int, other: int) -> DecisiveTest:
    """Exact two-sided binomial test of ``quixote`` against ``other`` wins (ties left out).

    Examples
    --------
    >>> test = decisive_test(3, 13)
    >>> test.favoured, round(test.pvalue, 4)
    ('other', 0.0213)
    """
    _check_counts(quixote, other)
    n = quixote + other
    pvalue = None if n == 0 else float(stats.binomtest(quixote, n, 0.5).pvalue)
    return DecisiveTest(quixote=quixote, other=other, pvalue=pvalue)


def equivalence_test(quixote: int, other: int, margin: float = 0.15) -> EquivalenceTest:
    """TOST of Quixote's share of decisive answers within ``0.5 +- margin``.

    The p-value is ``max(P(X >= q | 0.5 - margin), P(X <= q | 0.5 + margin))`` for ``q``
    Quixote wins of ``n`` decisive answers, ``X ~ Binomial(n, .)``.

    Examples
    --------
    >>> round(equivalence_test(50, 50, 0.15).pvalue, 4)
    0.0015
    >>> equivalence_test(3, 13).pvalue > 0.5
    True
    """
    _check_counts(quixote, other)
    if isinstance(margin, bool) or not isinstance(margin, float | int) or not 0 < margin < 0.5:
        raise ValueError(f"equivalence margin must be between 0 and 0.5, got {margin!r}")
    n = quixote + other
    if n == 0:
        return EquivalenceTest(margin=float(margin), pvalue=None)
    above_low = float(stats.binom.sf(quixote - 1, n, 0.5 - margin))
    below_high = float(stats.binom.cdf(quixote, n, 0.5 + margin))
    return EquivalenceTest(margin=float(margin), pvalue=max(above_low, below_high))
