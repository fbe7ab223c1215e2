"""One whole analysis of a study: counts, Tables 1-3, the family of tests, the order-effect
check and the sanity checks on the data, in one immutable :class:`StudyAnalysis`.

:func:`analyze_answers` analyses validated answers (preview sessions left out);
:func:`analyze_paper` analyses the paper's own counts and checks them against what the paper
states (Table 1, 83 users, 199 evaluations, the six p-values).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd
from scipy import stats

from analysis.answers_schema import COMPARISONS, CONDITIONS
from analysis.family_of_tests import ChoiceTests, choice_tests
from analysis.loading import without_preview
from analysis.order_effect import OrderEffect, order_effects
from analysis.paper import PaperReport, paper_counts, paper_reported
from analysis.tables import answers_from_counts, count_choices, table1

__all__ = ["SIGNIFICANCE_LEVEL", "StudyAnalysis", "analyze_answers", "analyze_paper"]

SIGNIFICANCE_LEVEL = 0.05
"""The paper's level: p < 0.05."""


@dataclass(frozen=True)
class StudyAnalysis:
    """Everything the report, the tables and ``--json`` are made from."""

    source: str
    """Where the answers came from (a file, a database, the paper)."""
    counts: pd.DataFrame
    """The tidy counts frame (:mod:`analysis.tables`)."""
    tests: ChoiceTests
    """The family of tests."""
    order_effects: tuple[OrderEffect, ...]
    """The order-effect check, over all answers and per comparison."""
    participants: int | None
    """Participants whose answers count (``None`` when the data does not say)."""
    evaluations: int
    """Answers that count."""
    preview_left_out: int
    """Answers from preview sessions, left out."""
    checks: tuple[str, ...]
    """Plain sentences on the data's consistency and balance."""
    alpha: float = SIGNIFICANCE_LEVEL
    """The significance level of the report's sentences."""

    def to_json(self) -> dict[str, object]:
        """The ``quixote analyze --json`` document (SPEC section 9, plus extra members)."""
        return {
            "source": self.source,
            "alpha": self.alpha,
            "participants": self.participants,
            "evaluations": self.evaluations,
            "preview_left_out": self.preview_left_out,
            "tests": [test.to_json() for test in self.tests],
            "order_effect": [
                {"scope": e.scope, "first": e.first, "second": e.second, "ties": e.ties,
                 "unknown": e.unknown, "pvalue": e.pvalue, "skipped": e.skipped}
                for e in self.order_effects],
            "checks": list(self.checks),
        }


def _balance_checks(counts: pd.DataFrame) -> list[str]:
    """Per condition: were the two comparisons shown about equally often?"""
    responses = table1(counts).set_index(["comparison", "condition"])["responses"]
    sentences = []
    for condition in CONDITIONS:
        baseline, human = (int(responses[(c, condition)]) for c in COMPARISONS)
        if baseline + human == 0:
            continue
        pvalue = stats.binomtest(baseline, baseline + human, 0.5).pvalue
        sentences.append(
            f"Assignment balance, {condition}: {baseline} answers against the baseline and "
            f"{human} against the human agent (two-sided binomial test of equal chances, "
            f"p = {pvalue:.3g}).")
    return sentences


def analyze_answers(answers: pd.DataFrame, source: str,
                    confidence: float = 0.95) -> StudyAnalysis:
    """Analyse validated answers (:func:`analysis.loading.validate_answers`).

    Examples
    --------
    >>> from analysis.tables import answers_from_counts
    >>> from analysis.paper import paper_counts
    >>> result = analyze_answers(answers_from_counts(paper_counts()).assign(participant="?"),
    ...                          source="example")
    >>> result.evaluations
    199
    """
    counted = without_preview(answers)
    counts = count_choices(counted)
    checks = []
    participants = None
    if "participant" in counted.columns:
        per_participant = counted.groupby("participant").size()
        participants = int(len(per_participant))
        early = int((per_participant < len(CONDITIONS)).sum())
        if participants:
            checks.append(
                f"{participants} participants gave {len(counted)} answers "
                f"({len(counted) / participants:.2f} each); {early} answered fewer than "
                f"{len(CONDITIONS)} conditions.")
    return StudyAnalysis(
        source=source, counts=counts, tests=choice_tests(counts, confidence),
        order_effects=order_effects(counted), participants=participants,
        evaluations=int(len(counted)), preview_left_out=int(len(answers) - len(counted)),
        checks=tuple(checks + _balance_checks(counts)))


def _paper_checks(counts: pd.DataFrame, tests: ChoiceTests, reported: PaperReport) -> list[str]:
    """Compare the paper's Tables 2-3 with what it states beside them."""
    derived = table1(counts).set_index(["comparison", "condition"])["responses"]
    mismatches = [f"{comparison} {condition}: printed {printed}, tables sum to "
                  f"{int(derived[(comparison, condition)])}"
                  for comparison, row in reported.table1_responses.items()
                  for condition, printed in row.items()
                  if int(derived[(comparison, condition)]) != printed]
    sums = {c: "/".join(str(int(derived[(c, k)])) for k in CONDITIONS) for c in COMPARISONS}
    checks = [
        "Table 1 as printed (human " + "/".join(
            str(reported.table1_responses["human"][k]) for k in CONDITIONS)
        + ", baseline " + "/".join(
            str(reported.table1_responses["baseline"][k]) for k in CONDITIONS)
        + f") {'matches' if not mismatches else 'does not match'} the sums of Tables 2 and 3 "
        f"(human {sums['human']}, baseline {sums['baseline']})"
        + (": " + "; ".join(mismatches) if mismatches else "") + ".",
    ]
    total = int(counts["count"].sum())
    checks.append(f"Tables 2 and 3 hold {total} answers; the paper reports "
                  f"{reported.evaluations} evaluations"
                  f"{'' if total == reported.evaluations else ' (they differ)'}.")
    most = len(CONDITIONS)
    checks.append(
        f"{reported.participants} users for {reported.evaluations} evaluations is "
        f"{reported.evaluations / reported.participants:.2f} per user (the paper: 2.4); with "
        f"at most {most} each, at least {math.ceil(reported.evaluations / most)} users were "
        f"needed, and {most * reported.participants - reported.evaluations} of the "
        f"{most * reported.participants} possible answers were not given.")
    agreeing = [t for t in tests
                if f"{t.chisquare.pvalue:.3g}" ==
                f"{reported.chisquare_pvalues[t.comparison][t.condition]:.3g}"]
    checks.append(f"The chi-square p-values reproduce the expected ones to three significant "
                  f"figures in {len(agreeing)} of {len(tests)} tests.")
    return checks


def analyze_paper(confidence: float = 0.95) -> StudyAnalysis:
    """Analyse the paper's own counts and check them against what the paper states.

    Examples
    --------
    >>> result = analyze_paper()
    >>> f"{result.tests.get('baseline', 'C1').chisquare.pvalue:.3g}"
    '1.26e-05'
    """
    counts = paper_counts()
    reported = paper_reported()
    tests = choice_tests(counts, confidence)
    return StudyAnalysis(
        source=f"the paper's counts ({reported.source})", counts=counts, tests=tests,
        order_effects=order_effects(answers_from_counts(counts)),
        participants=reported.participants, evaluations=int(counts["count"].sum()),
        preview_left_out=0,
        checks=tuple(_paper_checks(counts, tests, reported) + _balance_checks(counts)),
        alpha=reported.significance_level)
