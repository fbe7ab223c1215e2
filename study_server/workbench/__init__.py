"""The workbench: stories become an agent in the browser, with what it will do shown live.

Behind the researcher's token (``/researcher/workbench``) and on the command line
(``quixote workbench ...``), over the study's own database: a project holds stories; every
edit (stories, thresholds, event edits, the mapping) is a new version (:mod:`.store`); the
events, plot graph, tree and mapping are derived stage by stage (:mod:`.learning`); the exact
solver shows what the agent will do (:mod:`.behaviour`); Q-learning trains it in the
background (:mod:`.training`) and publishing adds it to the study's agents (:mod:`.publish`).
"""

from importlib import import_module

_HOMES = {"StoryError": "learning", "Workbench": "learning", "Conflict": "store",
          "NotFound": "store", "WorkbenchStore": "store"}
"""Each public name and the module it lives in, imported when first used: ``quixote``'s
command line registers ``quixote workbench`` without loading SQLAlchemy."""


__all__ = sorted(_HOMES)


def __getattr__(name: str):
    if name not in _HOMES:
        raise AttributeError(f"module 'study_server.workbench' has no attribute {name!r}")
    return getattr(import_module(f"study_server.workbench.{_HOMES[name]}"), name)
