"""The application factory.

``create_app(config)`` reads the study design, opens (and creates or migrates) the
database, loads and redacts the replays, and registers the participant and researcher
blueprints. Keys of ``config`` (all optional):

``DESIGN``         a design file path or a :class:`StudyDesign` (default: the shipped one)
``DATABASE_URL``   overrides the design's ``storage.database_url``
``REPLAYS``        overrides the design's ``storage.replays`` folder
``INSTANCE_PATH``  the instance folder (default ``$QUIXOTE_INSTANCE``, else Flask's)
``PLAYER_JS``      the replay player script (default: ``replays/static/player.js``)
``SECRET_KEY``, ``RESEARCHER_TOKEN``  (default: environment, else the instance folder)
``NEW_SESSIONS_PER_ADDRESS``  new sessions one address may start per window (0: no limit;
                   default :data:`study_server.services.limits.DEFAULT_SESSIONS_PER_ADDRESS`)
``NEW_SESSIONS_WINDOW_MINUTES``  that window (default 60)
``RESEARCHER_SESSION_LIFETIME``  how long a researcher login lasts, a ``timedelta`` (default 8
                   hours; checked on the server: :mod:`study_server.services.researcher_sessions`)
and any Flask setting (``SESSION_COOKIE_SECURE`` forces the cookie's ``Secure`` flag, which
is otherwise set whenever a request came over HTTPS).
"""

from __future__ import annotations

import os
from datetime import timedelta
from importlib import import_module
from pathlib import Path
from typing import Any

from flask import Flask

from replays import player_script_path
from study_server.design import StudyDesign, load_design
from study_server.journey_states import MAX_BODY_BYTES
from study_server.phases.comparisons.stimuli import load_stimuli
from study_server.phases.registry import load_phase
from study_server.routes import live_analysis, participant, researcher
from study_server.routes.context import install_refusals
from study_server.routes.security import install_security
from study_server.services.journey import Journey
from study_server.services.keys import instance_secret
from study_server.services.limits import (
    DEFAULT_SESSIONS_PER_ADDRESS,
    DEFAULT_WINDOW_MINUTES,
    SessionLimit,
)
from study_server.services.researcher_sessions import ResearcherSessions
from study_server.storage.db import create_study_engine, sqlite_url
from study_server.storage.schema import init_db
from study_server.workbench.publish import is_published_name, published_stimuli
from study_server.workbench.routes import install_workbench

__all__ = ["MAX_BODY_BYTES", "create_app"]


def _resolve(path: str, base: Path) -> Path:
    candidate = Path(path).expanduser()
    return candidate if candidate.is_absolute() else base / candidate


def create_app(config: dict[str, Any] | None = None) -> Flask:
    """A ready study server (a WSGI application) for one study design."""
    config = dict(config or {})
    instance = config.pop("INSTANCE_PATH", None) or os.environ.get("QUIXOTE_INSTANCE")
    app = Flask(__name__, instance_path=str(Path(instance).resolve()) if instance else None,
                instance_relative_config=True)
    instance_path = Path(app.instance_path)
    instance_path.mkdir(parents=True, exist_ok=True)
    design = config.pop("DESIGN", None)
    if not isinstance(design, StudyDesign):
        design = load_design(design)
    app.config.update(
        MAX_CONTENT_LENGTH=MAX_BODY_BYTES,
        SESSION_COOKIE_NAME="study_session",
        SESSION_COOKIE_HTTPONLY=True,
        SESSION_COOKIE_SAMESITE="Lax",
        PERMANENT_SESSION_LIFETIME=timedelta(days=30),
        # The cookie is sent again only when the session changes: re-signing it on every
        # request (a play's step is one) cost a tenth of a step, and a study lasts hours,
        # not the 30 days a cookie is valid from its last change.
        SESSION_REFRESH_EACH_REQUEST=False,
        PLAYER_JS=str(player_script_path()),
        NEW_SESSIONS_PER_ADDRESS=DEFAULT_SESSIONS_PER_ADDRESS,
        NEW_SESSIONS_WINDOW_MINUTES=DEFAULT_WINDOW_MINUTES,
        RESEARCHER_SESSION_LIFETIME=timedelta(hours=8),
    )
    token_given = bool(config.get("RESEARCHER_TOKEN"))
    app.config.update(config)
    if not app.config.get("SECRET_KEY"):
        app.config["SECRET_KEY"] = instance_secret(instance_path, "secret_key",
                                                   "QUIXOTE_SECRET_KEY")
    if not app.config.get("RESEARCHER_TOKEN"):
        app.config["RESEARCHER_TOKEN"] = instance_secret(instance_path, "researcher_token",
                                                         "QUIXOTE_RESEARCHER_TOKEN")
    app.config["RESEARCHER_TOKEN_SOURCE"] = (
        "the server's configuration" if token_given
        else "$QUIXOTE_RESEARCHER_TOKEN" if os.environ.get("QUIXOTE_RESEARCHER_TOKEN", "").strip()
        else str(instance_path / "researcher_token"))
    if not Path(app.config["PLAYER_JS"]).is_file():
        raise FileNotFoundError(f"replay player {app.config['PLAYER_JS']!r} does not exist")
    url = (app.config.get("DATABASE_URL") or design.database_url
           or sqlite_url(instance_path / "study.sqlite3"))
    replays = _resolve(app.config.get("REPLAYS") or design.replays, instance_path)
    phases = tuple(map(load_phase, design.phases))
    agents = (design.focal_agent, *design.comparison_agents)
    uses_replays = any(phase.uses_replays for phase in phases)
    stimuli = (load_stimuli(replays, [a for a in agents if not is_published_name(a)],
                            design.conditions, design.world) if uses_replays else {})
    engine = create_study_engine(url)
    init_db(engine)
    if uses_replays:
        stimuli.update(published_stimuli(engine, [a for a in agents if is_published_name(a)],
                                         design.conditions))
    key = app.config["SECRET_KEY"]
    key = key.encode() if isinstance(key, str) else key
    limit = SessionLimit(app.config["NEW_SESSIONS_PER_ADDRESS"],
                         app.config["NEW_SESSIONS_WINDOW_MINUTES"])
    app.extensions["quixote"] = Journey(design, stimuli, engine, key, session_limit=limit)
    app.extensions["quixote_researchers"] = ResearcherSessions(
        engine, key, app.config["RESEARCHER_SESSION_LIFETIME"])
    install_security(app)
    install_refusals(app)
    app.register_blueprint(participant.bp)
    app.register_blueprint(researcher.bp)
    app.register_blueprint(live_analysis.bp)
    for name in design.phases:  # each phase's routes, found by its name
        for blueprint in import_module(f"study_server.phases.{name}.routes").BLUEPRINTS:
            app.register_blueprint(blueprint)
    install_workbench(app, engine, design, instance_path)
    return app
