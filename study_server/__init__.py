"""Study server: a Flask application that runs the paper's user study with real participants
(blind, randomized pairwise comparisons of replays), stores every answer, and gives the
researcher a live view and exports.

Third stage of the pipeline: replays -> study -> answers. The layers, each importing only
the ones below it: the journey's states and the phase interface (``journey_states``, a
leaf); ``storage/``; the study design (``design``); ``services/`` (the journey); ``phases/``
(one package per phase: its fields, storage, steps, routes and pages); ``routes/`` (the
blueprints); the application factory (``app``); ``serving/`` (waitress, granian, WSGI
workers). ``create_app`` builds the application from a study design (``default_study.toml`` is the paper's, with balanced
assignment); ``quixote serve`` and ``quixote demo`` serve it with granian where the
``granian`` extra is installed on Linux, else with waitress
(``study_server.serving.listen.chosen_server``). The database view ``answers_export`` holds every
answer in the columns of ``analysis.answers_schema``.
"""

from importlib import import_module

_HOMES = {
    "create_app": "app",
    "create_study_engine": "storage.db",
    "init_db": "storage.schema",
    "DesignError": "design",
    "StudyDesign": "design",
    "load_design": "design",
    "parse_design": "design",
    "Journey": "services.journey",
    "Refused": "services.refusal",
    "unblind": "phases.comparisons.steps",
    "SCHEMA_VERSION": "storage.schema",
    "answers_export_query": "phases.comparisons.storage",
}
"""Each public name and the module it lives in, imported when first used: importing the
package (as ``quixote --help`` does for ``study_server.cli``) loads neither Flask nor
SQLAlchemy."""

__all__ = sorted(_HOMES)


def __getattr__(name: str):
    if name not in _HOMES:
        raise AttributeError(f"module 'study_server' has no attribute {name!r}")
    return getattr(import_module(f"study_server.{_HOMES[name]}"), name)
