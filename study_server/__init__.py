"""Study server: a Flask application that runs the paper's user study with real participants
(blind, randomized pairwise comparisons of replays), stores every answer, and gives the
researcher a live view and exports.

Third stage of the pipeline: replays -> study -> answers. ``create_app`` builds the
application from a study design (``default_study.toml`` is the paper's, with balanced
assignment); ``quixote serve`` and ``quixote demo`` serve it with granian where the
``granian`` extra is installed on Linux, else with waitress
(``study_server.listen.chosen_server``). The database view ``answers_export`` holds every
answer in the columns of ``analysis.answers_schema``.
"""

from importlib import import_module

_HOMES = {
    "create_app": "app",
    "create_study_engine": "db",
    "init_db": "db",
    "DesignError": "design",
    "StudyDesign": "design",
    "load_design": "design",
    "parse_design": "design",
    "Journey": "journey",
    "Refused": "journey",
    "unblind": "journey",
    "SCHEMA_VERSION": "schema",
    "answers_export_query": "schema",
}
"""Each public name and the module it lives in, imported when first used: importing the
package (as ``quixote --help`` does for ``study_server.cli``) loads neither Flask nor
SQLAlchemy."""

__all__ = sorted(_HOMES)


def __getattr__(name: str):
    if name not in _HOMES:
        raise AttributeError(f"module 'study_server' has no attribute {name!r}")
    return getattr(import_module(f"study_server.{_HOMES[name]}"), name)
