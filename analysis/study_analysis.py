"""One whole analysis of a study: counts, Tables 1-3, the family of tests, the order-effect
check, the participant-level tests, the ranking of every agent and the sanity checks on the
data, in one immutable :class:`StudyAnalysis`.

The settings that are the researcher's choices (equivalence margin, bootstrap and
permutation counts) come from :func:`analysis.settings.load_settings`.

:func:`analyze_answers` analyses validated answers (preview sessions left out);
:func:`analyze_paper` analyses the paper's own counts and checks them against what the paper
states (Table 1, 83 users, 199 evaluations, the six p-values).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd
from scipy import stats

from analysis.answers_schema import COMPARISONS, CONDITIONS, study_comparisons
from analysis.exact_multinomial import (
    MAX_OUTCOMES,
    can_enumerate,
    exact_multinomial_pvalue,
    outcome_count,
)
from analysis.family_of_tests import ChoiceTests, choice_tests
from analysis.loading import without_preview
from analysis.order_effect import OrderEffect, order_effects
from analysis.paper import PaperReport, paper_counts, paper_reported
from analysis.participant_tests import (
    ParticipantTest,
    participant_order_effect,
    participant_preference,
)
from analysis.ranking import Ranking, pairwise_outcomes, rank_agents
from analysis.settings import AnalysisSettings, load_settings
from analysis.tables import (
    agent_name,
    answers_from_counts,
    comparisons_of,
    count_choices,
    table1,
)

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
    ranking: Ranking
    """The Davidson ranking of every agent, with participant-bootstrap intervals."""
    participant_tests: tuple[ParticipantTest, ...]
    """The order effect and the per-comparison preference, participants as the unit."""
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
            "left_out": [{"comparison": c, "condition": k} for c, k in self.tests.left_out],
            "ranking": self.ranking.to_json(),
            "ranking_model": {"model": "Davidson (Bradley-Terry with ties)",
                              "tie_parameter": self.ranking.fit.tie_parameter,
                              "log_likelihood": self.ranking.fit.log_likelihood,
                              "bootstrap": self.ranking.bootstrap,
                              "confidence": self.ranking.confidence,
                              "participants": self.ranking.participants,
                              "identified": self.ranking.identified,
                              "unidentified_resamples": self.ranking.unidentified_resamples,
                              "intervals_estimable": self.ranking.intervals_estimable},
            "participant_tests": [
                {"scope": t.scope, "participants": t.participants, "for": t.for_count,
                 "against": t.against_count, "pvalue": t.pvalue, "method": t.method,
                 "skipped": t.skipped} for t in self.participant_tests],
            "order_effect": [
                {"scope": e.scope, "first": e.first, "second": e.second, "ties": e.ties,
                 "unknown": e.unknown, "pvalue": e.pvalue, "skipped": e.skipped}
                for e in self.order_effects],
            "checks": list(self.checks),
        }


def _balance_checks(counts: pd.DataFrame) -> list[str]:
    """Per condition: were the comparison agents shown about equally often?"""
    responses = table1(counts).set_index(["comparison", "condition"])["responses"]
    sentences = []
    comparisons = comparisons_of(counts)
    for condition in CONDITIONS:
        shown = [int(responses[(c, condition)]) for c in comparisons]
        if sum(shown) == 0:
            continue
        if len(shown) == 2:
            test = "two-sided binomial test"
            pvalue = stats.binomtest(shown[0], sum(shown), 0.5).pvalue
        elif can_enumerate(sum(shown), len(shown)):
            test = "exact multinomial test"
            pvalue = exact_multinomial_pvalue(shown)
        else:
            test = "chi-square test (too many answers to enumerate the exact test)"
            pvalue = stats.chisquare(shown).pvalue
        against = "; ".join(f"{n} against {agent_name(c)}"
                            for c, n in zip(comparisons, shown, strict=True))
        sentences.append(f"Assignment balance, {condition}: answers {against} ({test} of "
                         f"equal chances, p = {pvalue:.3g}).")
    return sentences


def _left_out_checks(tests: ChoiceTests) -> list[str]:
    return [f"Quixote vs {agent_name(c)}, {k}: no answers, so left out of the family "
            f"of tests ({len(tests)} tests remain for Holm's correction)."
            for c, k in tests.left_out]


def _large_cell_checks(tests: ChoiceTests) -> list[str]:
    sentences = []
    for t in tests:
        if t.enumerated:
            continue
        n, k = t.chisquare.n, len(t.chisquare.observed)
        sentences.append(
            f"Quixote vs {agent_name(t.comparison)}, {t.condition}: {n:,} answers have "
            f"{outcome_count(n, k):,} possible outcomes, more than the {MAX_OUTCOMES:,} the "
            "exact multinomial test enumerates, so its p-value is not computed and the "
            f"chi-square p-value is read ({n / k:,.0f} expected answers per choice, where the "
            "approximation is accurate).")
    return sentences


def _participant_tests(answers: pd.DataFrame,
                       settings: AnalysisSettings) -> tuple[ParticipantTest, ...]:
    present = [c for c in study_comparisons(answers["comparison"].dropna())
               if (answers["comparison"] == c).any()]
    rng = settings.permutation_seed
    return (participant_order_effect(answers, settings.permutations, rng),
            *(participant_preference(answers, c, settings.permutations, rng) for c in present))


def _ranking(answers: pd.DataFrame, settings: AnalysisSettings) -> Ranking:
    return rank_agents(pairwise_outcomes(answers), settings.bootstrap, settings.confidence,
                       settings.ranking_seed)


def analyze_answers(answers: pd.DataFrame, source: str, confidence: float = 0.95,
                    settings: AnalysisSettings | None = None) -> StudyAnalysis:
    """Analyse validated answers (:func:`analysis.loading.validate_answers`).

    An export with no answers that count (none at all, or only preview ones) is refused
    with a ``ValueError`` naming the source: there is nothing to report.

    Examples
    --------
    >>> from analysis.tables import answers_from_counts
    >>> from analysis.paper import paper_counts
    >>> result = analyze_answers(answers_from_counts(paper_counts()).assign(participant="?"),
    ...                          source="example", settings=AnalysisSettings(bootstrap=20))
    >>> result.evaluations
    199
    """
    settings = settings or load_settings()
    counted = without_preview(answers)
    if len(counted) == 0:
        raise ValueError(f"{source}: no answers to analyse ({len(answers)} rows, "
                         f"{len(answers) - len(counted)} of them from preview sessions); "
                         "expected at least one participant's answer")
    counts = count_choices(counted)
    tests = choice_tests(counts, confidence, settings.equivalence_margin)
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
        source=source, counts=counts, tests=tests,
        order_effects=order_effects(counted), participants=participants,
        evaluations=int(len(counted)), preview_left_out=int(len(answers) - len(counted)),
        checks=tuple(checks + _balance_checks(counts) + _left_out_checks(tests)
                     + _large_cell_checks(tests)),
        ranking=_ranking(counted, settings),
        participant_tests=_participant_tests(counted, settings))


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


def analyze_paper(confidence: float = 0.95,
                  settings: AnalysisSettings | None = None) -> StudyAnalysis:
    """Analyse the paper's own counts and check them against what the paper states.

    Examples
    --------
    >>> result = analyze_paper(settings=AnalysisSettings(bootstrap=20, permutations=100))
    >>> f"{result.tests.get('baseline', 'C1').chisquare.pvalue:.3g}"
    '1.26e-05'
    """
    settings = settings or load_settings()
    counts = paper_counts()
    reported = paper_reported()
    tests = choice_tests(counts, confidence, settings.equivalence_margin)
    answers = answers_from_counts(counts)
    return StudyAnalysis(
        source=f"the paper's counts ({reported.source})", counts=counts, tests=tests,
        order_effects=order_effects(answers),
        ranking=_ranking(answers, settings),
        participant_tests=_participant_tests(answers, settings),
        participants=reported.participants, evaluations=int(counts["count"].sum()),
        preview_left_out=0,
        checks=tuple(_paper_checks(counts, tests, reported) + _balance_checks(counts)),
        alpha=reported.significance_level)
