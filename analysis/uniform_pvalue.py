"""The p-value of departure from uniform that the analysis reads, for one cell or many.

The paper's chi-square p-value approximates the exact multinomial one; where the expected
count per answer is under 5 (:func:`analysis.goodness_of_fit.chisquare_is_doubtful`: below
15 answers in a cell) the approximation is doubtful and the analysis reads the exact
p-value instead. The report reads it for each cell
(:attr:`analysis.family_of_tests.ChoiceTest.uniform_pvalue`); :func:`read_uniform_pvalues`
reads it for many simulated or enumerated cells at once, so the power plan's ``uniform``
test is the test the report will run at that size.
"""

from __future__ import annotations

import numpy as np

from analysis.exact_multinomial import exact_multinomial_pvalue
from analysis.goodness_of_fit import chisquare_is_doubtful, uniform_chisquare

__all__ = ["UNIFORM_TESTS", "read_uniform_pvalues", "uniform_test_of"]

UNIFORM_TESTS = ("exact", "chisquare")
"""The two p-values of departure from uniform: the exact multinomial one and the
chi-square approximation."""


def uniform_test_of(n: int, categories: int = 3) -> str:
    """Which p-value the analysis reads for ``n`` answers: ``exact`` or ``chisquare``.

    Examples
    --------
    >>> uniform_test_of(10), uniform_test_of(36)
    ('exact', 'chisquare')
    """
    return "exact" if chisquare_is_doubtful(n, categories) else "chisquare"


def read_uniform_pvalues(samples: np.ndarray) -> np.ndarray:
    """The p-value the analysis reads for each row of counts: exact for the rows it reads
    exactly, chi-square for the others.

    The exact p-value under the uniform null does not depend on the order of the counts,
    so it is computed once per distinct sorted row.

    Examples
    --------
    >>> [f"{p:.3g}" for p in read_uniform_pvalues(np.array([[2, 0, 0], [23, 2, 7]]))]
    ['0.333', '1.26e-05']
    """
    counts = np.asarray(samples, dtype=np.int64)
    _, pvalues = uniform_chisquare(counts)
    pvalues = np.array(pvalues, dtype=float)
    categories = counts.shape[-1]
    exact = np.asarray(chisquare_is_doubtful(counts.sum(axis=-1).reshape(-1), categories))
    if exact.any():
        rows = counts.reshape(-1, categories)[exact]
        distinct, inverse = np.unique(np.sort(rows, axis=-1), axis=0, return_inverse=True)
        table = np.array([exact_multinomial_pvalue(row) for row in distinct])
        flat = pvalues.reshape(-1)
        flat[exact] = table[inverse.reshape(-1)]
        pvalues = flat.reshape(pvalues.shape)
    return pvalues
