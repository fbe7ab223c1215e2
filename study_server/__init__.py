"""Study server: a Flask application that runs the paper's user study with real participants
(blind, randomized pairwise comparisons of replays), stores every answer, and gives the
researcher a live view and exports.

Third stage of the pipeline: replays -> study -> answers. ``create_app`` builds the
application from a study design (``default_study.toml`` is the paper's, with balanced
assignment); ``quixote serve`` and ``quixote demo`` serve it with waitress. The database view
``answers_export`` holds every answer in the columns of ``analysis.answers_schema``.
"""

from study_server.app import create_app
from study_server.db import create_study_engine, init_db
from study_server.design import DesignError, StudyDesign, load_design, parse_design
from study_server.journey import Journey, Refused, unblind
from study_server.schema import SCHEMA_VERSION, answers_export_query

__all__ = [
    "DesignError",
    "Journey",
    "Refused",
    "SCHEMA_VERSION",
    "StudyDesign",
    "answers_export_query",
    "create_app",
    "create_study_engine",
    "init_db",
    "load_design",
    "parse_design",
    "unblind",
]
