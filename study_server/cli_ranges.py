"""The ranges of the study server's numeric command-line options (``quixote serve``,
``demo``, ``humans``, ``workbench``), checked as the option is read, before any work: a bad
value (``--port 70000``, ``--resamples 0``) ends the command with one line naming the option
and what was expected, exit status 2 (:func:`analysis.cli_options.in_range`).

Imports only :mod:`analysis.cli_options` and :mod:`analysis.numeric_range` (the standard
library beneath), so ``quixote --help`` stays fast.
"""

from __future__ import annotations

from analysis.cli_options import in_range
from analysis.numeric_range import NumericRange

__all__ = ["COUNT", "EPISODES", "PORT", "SEED", "SESSIONS_PER_ADDRESS", "THREADS", "VERSION"]

PORT = in_range(NumericRange(whole=True, low=0, high=65535))
"""A TCP port (0 picks a free one)."""
THREADS = in_range(NumericRange(whole=True, low=1, high=1024))
"""Threads serving requests."""
SESSIONS_PER_ADDRESS = in_range(NumericRange(whole=True, low=0))
"""New sessions one address may start per window (0: no limit)."""
EPISODES = in_range(NumericRange(whole=True, low=1))
"""Training episodes."""
SEED = in_range(NumericRange(whole=True, low=0, high=2**32 - 1))
"""A random seed (numpy's range)."""
COUNT = in_range(NumericRange(whole=True, low=1))
"""A number of things to do, at least one (bootstrap resamples)."""
VERSION = in_range(NumericRange(whole=True, low=1))
"""A workbench project's version (they count from 1)."""
