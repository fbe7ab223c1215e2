"""The workbench's pages and JSON API under ``/researcher/workbench``, behind the
researcher's token. Pages render a project version; every change is a JSON POST naming the
version it was made on (``{"base": n, "edit": {...}}``), answered with the new version or a
4xx ``{"error": why}`` (409 when the project changed under it)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from flask import (
    Blueprint,
    Flask,
    Response,
    abort,
    current_app,
    jsonify,
    redirect,
    render_template,
    request,
    url_for,
)
from sqlalchemy import Engine

from agents.story_learning.clustering_names import DESCRIPTIONS
from study_server.design import StudyDesign
from study_server.routes.context import bearer_token_given, researcher_only
from study_server.routes.security import csrf_token, require_csrf
from study_server.routes.svg_pictures import svg_response
from study_server.workbench.event_edits import EditError
from study_server.workbench.learning import StoryError
from study_server.workbench.project import STORY_FORMATS
from study_server.workbench.service import UPLOAD_LIMIT_BYTES, WorkbenchService
from study_server.workbench.store import Conflict, NotFound
from study_server.workbench.training import RULE_OPTIONS, fail_orphaned_jobs, rule_name

__all__ = ["PAGES", "UPLOAD_BODY_BYTES", "bp", "install_workbench"]

bp = Blueprint("workbench", __name__, url_prefix="/researcher/workbench",
               template_folder="templates", static_folder="static",
               static_url_path="/static")

PAGES = (("stories", "Stories"), ("events", "Events"), ("graph", "Plot graph"),
         ("mapping", "Mapping"), ("agent", "What the agent will do"),
         ("train", "Train and publish"), ("versions", "Versions"))
"""The project's pages, in the order of the pipeline."""
UPLOAD_BODY_BYTES = UPLOAD_LIMIT_BYTES + 64 * 1024
"""A multipart upload's body: the file plus its form fields and boundaries."""


def install_workbench(app: Flask, engine: Engine, design: StudyDesign,
                      instance_path: Path) -> None:
    """Register the workbench on ``app``: its service, its worker, its blueprint.

    With ``WORKBENCH_WARM_UP`` set (``quixote serve`` sets it), the service warms up in the
    background (:meth:`WorkbenchService.warm_up`): at once when the database holds projects,
    else at the first workbench page a researcher opens, so that a server whose researchers never
    open the workbench never loads what it needs."""
    fail_orphaned_jobs(engine)
    workbench = app.extensions["workbench"] = WorkbenchService(
        engine, instance_path / "workbench", design,
        background=not app.config.get("WORKBENCH_FOREGROUND", False))
    app.register_blueprint(bp)
    if app.config.get("WORKBENCH_WARM_UP", False) and workbench.store.projects():
        workbench.start_warm_up(_page_templates(app))


def _page_templates(app: Flask):
    """Compile the pages' templates (Jinja compiles one when it is first rendered)."""
    return lambda: [app.jinja_env.get_template(f"workbench/{name}.html") for name, _ in PAGES]


@bp.after_request
def _warm_up(response: Response) -> Response:
    if (response.status_code < 400 and request.endpoint != "workbench.static"
            and current_app.config.get("WORKBENCH_WARM_UP", False)):
        # A researcher's request (the token was accepted): warm up, once.
        service().start_warm_up(_page_templates(current_app._get_current_object()))
    return response


def service() -> WorkbenchService:
    """The workbench of this application."""
    return current_app.extensions["workbench"]


def _error(status: int, message: str, **extra: Any):
    return jsonify(error=message, status=status, **extra), status


@bp.errorhandler(Conflict)
def _conflict(error: Conflict):
    return _error(409, str(error))


@bp.errorhandler(NotFound)
def _not_found(error: NotFound):
    return _error(404, str(error))


@bp.errorhandler(StoryError)
def _story_error(error: StoryError):
    return _error(400, str(error), line=error.line)


@bp.errorhandler(EditError)
@bp.errorhandler(ValueError)
def _bad_edit(error: ValueError):
    return _error(400, str(error))


@bp.errorhandler(413)
def _too_large(_error):
    return _error(413, f"request body too large; expected a story file or text of at most "
                       f"{UPLOAD_LIMIT_BYTES} bytes", limit=UPLOAD_LIMIT_BYTES)


@bp.errorhandler(KeyError)
def _no_job(error: KeyError):
    return _error(404, str(error.args[0]) if error.args else "not found")


def _json() -> dict[str, Any]:
    if not bearer_token_given():  # researcher_only has checked the token itself
        require_csrf()
    body = request.get_json(silent=True)
    if not isinstance(body, dict):
        abort(400, description="expected a JSON object body")
    return body


# -- pages ------------------------------------------------------------------------------
@bp.get("/")
@researcher_only
def index():
    """The projects (with search) and the published agents."""
    search = request.args.get("q", "")
    return render_template("workbench/index.html", design=service().design,
                           projects=service().store.projects(search), search=search,
                           worlds=service().worlds(),
                           published=service().published(), csrf=csrf_token())


@bp.get("/p/<int:project>/")
@researcher_only
def project_home(project: int):
    """A project opens on its stories."""
    return redirect(url_for(".page", project=project, name="stories"))


@bp.get("/p/<int:project>/<name>")
@researcher_only
def page(project: int, name: str):
    """One page of a project, at its latest version (or ``?version=n``)."""
    if name not in dict(PAGES):
        abort(404, description=f"no workbench page {name!r}; expected one of "
                               f"{[p for p, _ in PAGES]!r}")
    number = request.args.get("version", type=int)
    view = service().overview(project, number, replays=name == "agent")
    extra: dict[str, Any] = {}
    if name == "stories" and view["learned"]:
        q = request.args.get("q", "").strip().lower()
        stories = [s for s in view["learned"]["stories"]
                   if not q or q in s["id"].lower()
                   or any(q in x["text"].lower() for x in s["sentences"])]
        extra = {"search": request.args.get("q", ""), "found": stories}
    elif name == "graph":
        extra = {"clusterings": DESCRIPTIONS}
    elif name == "mapping":
        extra = {"options": service().options(project)}
    elif name == "train":
        extra = {"jobs": service().jobs(project), "published": service().published(),
                 "rule_name": rule_name, "rule_options": RULE_OPTIONS}
    elif name == "versions":
        extra = {"versions": service().store.versions(project)}
    return render_template(f"workbench/{name}.html", design=service().design, view=view,
                           pages=PAGES, current=name, csrf=csrf_token(),
                           formats=STORY_FORMATS, limit=UPLOAD_LIMIT_BYTES, **extra)


@bp.get("/p/<int:project>/graph.svg")
@researcher_only
def graph_svg(project: int):
    """The plot graph as SVG (404 when the ordering stage is not installed)."""
    svg = service().graph_svg(project, request.args.get("version", type=int))
    if svg is None:
        abort(404, description="no plot graph: the ordering stage is not installed")
    return svg_response(svg)


# -- the API ----------------------------------------------------------------------------
@bp.post("/api/projects")
@researcher_only
def create_project():
    """``{"name", "world"}`` -> the new project (``world``: a shipped world file's name,
    default Pharmacy World's)."""
    body = _json()
    return jsonify(service().create(body.get("name"), body.get("world"))), 201


@bp.get("/api/p/<int:project>")
@researcher_only
def overview(project: int):
    """The derived project (``?version=n``; ``?replays=1`` adds the participant views)."""
    return jsonify(service().overview(project, request.args.get("version", type=int),
                                      replays=request.args.get("replays") == "1"))


@bp.post("/api/p/<int:project>/edit")
@researcher_only
def edit(project: int):
    """``{"base": n, "edit": {...}}`` -> ``{"version", "note", ...}`` (pasted stories may
    make the body as large as an upload)."""
    request.max_content_length = UPLOAD_BODY_BYTES
    body = _json()
    return jsonify(service().edit(project, body.get("base"), body.get("edit")))


@bp.post("/api/p/<int:project>/upload")
@researcher_only
def upload(project: int):
    """A story file (multipart: ``file``, ``format``, ``base``), at most the upload limit."""
    length = request.content_length
    if length is not None and length > UPLOAD_BODY_BYTES:
        return _error(413, f"upload of {length} bytes is too large; expected a story file "
                           f"of at most {UPLOAD_LIMIT_BYTES} bytes", limit=UPLOAD_LIMIT_BYTES)
    request.max_content_length = UPLOAD_BODY_BYTES
    if not bearer_token_given():
        require_csrf()
    given = request.files.get("file")
    if given is None:
        return _error(400, "no file; expected a story file in the field 'file'")
    try:
        data = given.read(UPLOAD_LIMIT_BYTES + 1)
    finally:
        given.close()
    if len(data) > UPLOAD_LIMIT_BYTES:
        return _error(413, f"{given.filename}: too large; expected a story file of at most "
                           f"{UPLOAD_LIMIT_BYTES} bytes", limit=UPLOAD_LIMIT_BYTES)
    base = request.form.get("base", type=int)
    return jsonify(service().upload(project, base, data, request.form.get("format", "auto"),
                                    Path(given.filename or "upload").name))


@bp.get("/api/p/<int:project>/progress")
@researcher_only
def progress(project: int):
    """How far along the project's latest upload or edit is: ``{"running", "what", "stage",
    "label", "fraction", "stages", "seconds"}`` (the page polls it while it waits)."""
    return jsonify(service().progress.of(service().store.project(project)["id"]))


@bp.get("/api/p/<int:project>/compare")
@researcher_only
def compare(project: int):
    """What changed from ``?old=`` to ``?new=``."""
    old, new = request.args.get("old", type=int), request.args.get("new", type=int)
    if old is None or new is None:
        return _error(400, "expected ?old=<version>&new=<version>")
    return jsonify(service().store.compare(project, old, new))


@bp.post("/api/p/<int:project>/train")
@researcher_only
def train(project: int):
    """``{"version", "episodes", "seed", "options"}`` -> the queued job (``options``: a list
    of Q-learning's options, ``expected_outcomes`` and ``optimistic``; none: the paper's)."""
    body = _json()
    return jsonify(service().train(project, body.get("version"),
                                   body.get("episodes", 200_000), body.get("seed", 0),
                                   body.get("options", []))), 202


@bp.get("/api/jobs/<job_id>")
@researcher_only
def job(job_id: str):
    """A training job: status, progress, result."""
    return jsonify(service().job(job_id))


@bp.post("/api/jobs/<job_id>/publish")
@researcher_only
def publish(job_id: str):
    """``{"name": "wb-..."}`` -> the published agent and the design that adds it."""
    return jsonify(service().publish(job_id, _json().get("name"))), 201
