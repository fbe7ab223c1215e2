"""The study server for a WSGI server with several worker processes (gunicorn on Linux, the
``workers`` extra):

    QUIXOTE_INSTANCE=instance QUIXOTE_DATABASE_URL=sqlite:///instance/study.sqlite3 \\
        gunicorn --workers 2 --worker-class gthread --threads 16 \\
        'study_server.serving.wsgi:app_from_environment()'

Each worker builds its own application (its own database pool and group-commit writer);
the workers share the study through the database: SQLite's file lock (its busy timeout
arbitrates between processes) or PostgreSQL. ``quixote serve`` (one process, granian or
waitress) stays the default; ``benchmarks/serve.py --workers N`` measures this instead.
Settings come from the environment: ``QUIXOTE_DESIGN`` (a design file; default the shipped
one), ``QUIXOTE_DATABASE_URL``, ``QUIXOTE_REPLAYS``, ``QUIXOTE_INSTANCE``, and the keys'
``QUIXOTE_SECRET_KEY`` / ``QUIXOTE_RESEARCHER_TOKEN`` (else the instance folder's files,
which every worker then reads alike). The application's own body cap and JSON errors hold
here too, but gunicorn's own refusals (a malformed request, say) are its plain pages, and
it does not cap bodies itself: put it behind a reverse proxy that does.
"""

from __future__ import annotations

import os

from flask import Flask

from study_server.app import create_app
from study_server.serving.long_lived import freeze_long_lived

__all__ = ["app_from_environment"]

_SETTINGS = {"QUIXOTE_DESIGN": "DESIGN", "QUIXOTE_DATABASE_URL": "DATABASE_URL",
             "QUIXOTE_REPLAYS": "REPLAYS"}


def app_from_environment() -> Flask:
    """:func:`study_server.app.create_app` configured from the environment."""
    app = create_app({"WORKBENCH_WARM_UP": True,
                      **{key: os.environ[name] for name, key in _SETTINGS.items()
                         if os.environ.get(name)}})
    freeze_long_lived()  # as quixote serve does
    return app
