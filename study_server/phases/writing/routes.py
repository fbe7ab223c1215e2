"""The writing phase's routes: the participant's JSON and the researcher's stories pages.

``GET /api/story`` (the draft, its revision and the limits), ``POST /api/story/draft``
(``{"lines": [...], "revision": n}``), ``POST /api/story/submit`` (``{"lines": [...]}``); the
researcher's ``/researcher/stories`` (the list with each story's state),
``/researcher/stories.json``, ``/researcher/stories.txt`` (numbered) and
``/researcher/stories.jsonl`` (``?preview=include`` adds preview sessions' stories; a
numbered export that could not be read back as written is a 409 naming the story and line).
"""

from __future__ import annotations

from functools import partial
from typing import Any

from flask import Blueprint, Response, abort, jsonify, render_template, request, url_for

from study_server.phases.writing.steps import read_story, save_draft, submit_story
from study_server.phases.writing.storage import stories_jsonl, stories_numbered, story_rows
from study_server.routes.context import journey, json_body, researcher_only, session_id
from study_server.routes.security import csrf_token, require_csrf
from study_server.storage.db import read_transaction

__all__ = ["BLUEPRINTS"]

participant_bp = Blueprint("writing", __name__, template_folder="templates",
                           static_folder="static", static_url_path="/static/writing")
researcher_bp = Blueprint("stories", __name__, url_prefix="/researcher")


@participant_bp.get("/api/story")
def api_story():
    """The participant's draft, its revision, the limits and what was submitted."""
    return jsonify(journey().read(session_id(), partial(read_story, journey())))


@participant_bp.post("/api/story/draft")
def api_draft():
    """Save the draft: ``{"lines": [...], "revision": n}``; the new revision."""
    require_csrf()
    body = json_body()
    return jsonify(journey().step(session_id(), partial(
        save_draft, journey(), lines=body.get("lines"), revision=body.get("revision"))))


@participant_bp.post("/api/story/submit")
def api_submit():
    """Submit the story ``{"lines": [...]}``; 200 only once it is stored."""
    require_csrf()
    body = json_body()
    result = journey().step(session_id(), partial(submit_story, journey(),
                                                   lines=body.get("lines")))
    return jsonify({**result, "next": url_for("participant.study")})


def _rows() -> list[dict[str, Any]]:
    with read_transaction(journey().engine) as connection:
        return story_rows(connection, journey().design.abandon_after_minutes)


def _with_preview() -> bool:
    given = request.args.get("preview", "exclude")
    if given not in ("exclude", "include"):
        abort(400, description=f"preview {given!r} is not valid; expected 'exclude' or "
                               "'include'")
    return given == "include"


@researcher_bp.get("/stories")
@researcher_only
def stories_page():
    """Every story with its state and its sentences (shown escaped)."""
    return render_template("writing/stories.html", design=journey().design,
                           stories=_rows(), csrf=csrf_token())


@researcher_bp.get("/stories.json")
@researcher_only
def stories_json():
    """Every story (drafts too) with its state."""
    return jsonify(stories=_rows())


_EXPORTS = {"txt": (stories_numbered, "text/plain"),
            "jsonl": (stories_jsonl, "application/jsonl")}


@researcher_bp.get("/stories.<kind>")
@researcher_only
def stories_export(kind: str):
    """The submitted stories, numbered (``.txt``) or as JSON lines (``.jsonl``)."""
    if kind not in _EXPORTS:
        abort(404, description=f"no export {kind!r}; expected stories.txt or stories.jsonl")
    write, mimetype = _EXPORTS[kind]
    try:
        text = write(_rows(), preview=_with_preview())
    except ValueError as error:  # a story stored before the rules refused what it holds
        abort(409, description=str(error))
    return Response(text,
                    mimetype=f"{mimetype}; charset=utf-8", headers={
                        "Content-Disposition": f'attachment; filename="stories.{kind}"'})


BLUEPRINTS = (participant_bp, researcher_bp)
"""The participant's JSON and the researcher's stories pages."""
