"""Objects a server keeps for its whole life, moved out of the garbage collector's sight.

Python's full (oldest-generation) collection walks every object the process holds. A study
server holds the application's modules, the compiled world's tables and, once the workbench
has warmed up, the parser's and encoder's models: a full collection then stops every request
thread for the length of that walk. Measured under ``benchmarks/play.py`` (100 players), the
three full collections of a run took 57-82 ms each, every one in some player's step; after
:func:`freeze_long_lived` at start they took 1.9-3.4 ms. What is frozen is never collected, so
this is for what lives as long as the process, called once it is built (and again after the
workbench has loaded its models).
"""

from __future__ import annotations

import gc

__all__ = ["freeze_long_lived"]


def freeze_long_lived() -> None:
    """Collect what is garbage now, then move every object left into the permanent
    generation (``gc.freeze``), which later collections do not walk."""
    gc.collect()
    gc.freeze()
