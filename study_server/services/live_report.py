"""The live report's analyses, cached by the answers they were made from and, in a server,
made in the background as answers arrive, so that the researcher's visit reads one made.

A :class:`Report` is keyed by ``(answers stored, the latest one's time)``: one cheap query
tells whether it is current. Without the background (the default of an application made
by ``create_app``), a visit that finds the report behind makes it then, as before. With it
(``quixote serve`` turns it on), a thread started at the server's first request checks the
key every ``interval`` seconds and makes the report (analysis, tables, figures) when the key
has changed; a visit then reads the latest report at once, and says how many answers came
after it. At 300 answers the first visit took 5.0 s here, on a machine with a load average
of 4 (33-43 s on a busier one): the ranking's bootstrap 1.9 s, the power plan 1.6 s,
importing the analysis (scipy, matplotlib) and the tables the rest; the figures, loaded by
the page after it, 0.3 s each.
"""

from __future__ import annotations

import logging
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from sqlalchemy import Engine, func, select

from study_server.phases.comparisons.answer_tables import answers_frame
from study_server.phases.comparisons.storage import answer_rows, answers
from study_server.services.report_content import figures, power_plan, sections
from study_server.storage.db import read_transaction

__all__ = ["LiveReports", "Report"]

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class Report:
    """The report of the answers stored at one moment."""

    key: tuple[int, str | None]
    """(answers stored, the latest one's time): the answers it was made from."""
    analysis: Any
    """``analyze_answers``'s result, or None when it refused (``error`` says why)."""
    error: str | None
    warnings: tuple[str, ...]
    """The analysis's warnings, one line each."""
    sections: dict[str, Any] = field(default_factory=dict)
    """The tables (HTML) and sentences the page shows (:func:`report_content.sections`)."""
    figures: dict[str, str] = field(default_factory=dict)
    """SVG text by figure name."""
    seconds: float = 0.0
    """How long it took to make."""


class LiveReports:
    """The latest report of one study database, made on demand or in the background."""

    def __init__(self, engine: Engine, settings: Callable[[], Any],
                 plan: Callable[[], Any] = lambda: None, interval: float = 10.0) -> None:
        """``settings``: the analysis settings and ``plan``: the power plan given, if any
        (see :func:`report_content.power_plan`), both read when first needed;
        ``interval``: seconds between the background's checks."""
        self.engine = engine
        self.interval = interval
        self.made = 0
        """Reports made so far."""
        self._settings = settings
        self._given_plan = plan
        self._plan: dict[tuple[str, str], int | None] | None = None
        self._latest: Report | None = None
        # One report at a time: the others wait and read its result. It also keeps the
        # warnings right, because warnings.catch_warnings changes the process's filters, not
        # the thread's: a second recording begun inside the first would take the first's
        # warnings, and the first's end would restore the filters under the second.
        self._lock = threading.Lock()
        self._background: threading.Thread | None = None
        self._start_lock = threading.Lock()
        self._stopping = threading.Event()

    def key(self) -> tuple[int, str | None]:
        """The key of the answers stored now."""
        with read_transaction(self.engine) as connection:
            return tuple(connection.execute(
                select(func.count(), func.max(answers.c.answered_at))).one())

    def latest_key(self) -> tuple[int, str | None] | None:
        """The key of the latest report made (None before the first)."""
        latest = self._latest
        return None if latest is None else latest.key

    def plan(self) -> dict[tuple[str, str], int | None]:
        """Answers per cell the power plan asks for (made once)."""
        with self._lock:
            if self._plan is None:
                self._plan = power_plan(self._given_plan(), self._settings())
            return self._plan

    def report(self) -> Report:
        """The report to show now: the latest one when the background keeps it (however
        few answers behind), else one of the answers stored now."""
        latest = self._latest
        if latest is not None and self.running():
            return latest
        return self.make()

    def make(self) -> Report:
        """The report of the answers stored now (made unless the latest one is)."""
        with self._lock:
            key = self.key()
            if self._latest is not None and self._latest.key == key:
                return self._latest
            began = time.perf_counter()
            with read_transaction(self.engine) as connection:
                rows = answer_rows(connection)
            report = self._analyse(key, rows)
            self._latest = replace(report, seconds=time.perf_counter() - began)
            self.made += 1
            return self._latest

    def _analyse(self, key, rows) -> Report:
        # the analysis (pandas, scipy.stats) loads with the first report, not with the server
        from analysis.study_analysis import analyze_answers

        result, error = None, None
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = analyze_answers(answers_frame(rows), source="the study database",
                                         settings=self._settings())
            except ValueError as refusal:
                error = str(refusal)
            drawn = {} if result is None else figures(result)
        said = tuple(dict.fromkeys(" ".join(str(w.message).split()) for w in caught))
        return Report(key=key, analysis=result, error=error, warnings=said,
                      sections={} if result is None else sections(result), figures=drawn)

    def running(self) -> bool:
        """Whether the background keeps the report."""
        return self._background is not None and self._background.is_alive()

    def start(self) -> threading.Thread:
        """The background, started once (the same thread after that)."""
        with self._start_lock:
            if self._background is None:
                self._background = threading.Thread(target=self._keep, daemon=True,
                                                    name="live-report")
                self._background.start()
            return self._background

    def stop(self, seconds: float = 30) -> None:
        """End the background (waiting up to ``seconds`` for a report being made)."""
        self._stopping.set()
        if self._background is not None:
            self._background.join(seconds)

    def _keep(self) -> None:
        self.plan()
        while not self._stopping.is_set():
            try:
                key = self.key()
                if key[0] and (self._latest is None or self._latest.key != key):
                    self.make()
            except Exception:  # noqa: BLE001 - logged; the next round tries again
                _LOG.exception("the live report could not be made")
            self._stopping.wait(self.interval)
