"""The writing phase: the participant writes a story about the task, one simple sentence per
line, as the crowd workers of Li et al. did; the stories are exported for
``quixote stories learn``.

State ``writing``. Design section ``[writing]`` (the prompt, instructions, a worked example,
the limits; see ``default_study.toml``). On arrival an empty draft is stored (table
``stories``, :mod:`study_server.phases.story_store`); the page (``writing.html``,
``static/writing.js``) saves the draft as the participant types; submitting stores the
story and ends the phase.

Routes: ``GET /api/story`` (the draft, its revision and the limits), ``POST
/api/story/draft`` (``{"lines": [...], "revision": n}``), ``POST /api/story/submit``
(``{"lines": [...]}``); the researcher's ``/researcher/stories`` (the list with each story's
state), ``/researcher/stories.json``, ``/researcher/stories.txt`` (numbered) and
``/researcher/stories.jsonl`` (``?preview=include`` adds preview sessions' stories).
"""

from __future__ import annotations

from functools import partial
from typing import Any

from flask import Blueprint, Response, abort, jsonify, render_template, request, url_for

from study_server.db import read_transaction
from study_server.design import _text
from study_server.journey import Refused
from study_server.participant import _json_body, _session_id, journey
from study_server.phases import Phase
from study_server.phases.story_rules import MAX_SENTENCES, writing_settings
from study_server.phases.story_store import (
    begin_story,
    read_story,
    save_draft,
    stories_jsonl,
    stories_numbered,
    story_rows,
    story_status,
    submit_story,
)
from study_server.researcher import researcher_only
from study_server.security import csrf_token, require_csrf

__all__ = ["PHASE"]

participant_bp = Blueprint("writing", __name__)
researcher_bp = Blueprint("stories", __name__, url_prefix="/researcher")


@participant_bp.errorhandler(Refused)
def _refused(error: Refused):
    return jsonify(error=error.message, status=error.status), error.status


@participant_bp.get("/api/story")
def api_story():
    """The participant's draft, its revision, the limits and what was submitted."""
    return jsonify(journey().read(_session_id(), partial(read_story, journey())))


@participant_bp.post("/api/story/draft")
def api_draft():
    """Save the draft: ``{"lines": [...], "revision": n}``; the new revision."""
    require_csrf()
    body = _json_body()
    return jsonify(journey().step(_session_id(), partial(
        save_draft, journey(), lines=body.get("lines"), revision=body.get("revision"))))


@participant_bp.post("/api/story/submit")
def api_submit():
    """Submit the story ``{"lines": [...]}``; 200 only once it is stored."""
    require_csrf()
    body = _json_body()
    result = journey().step(_session_id(), partial(submit_story, journey(),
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
    return render_template("researcher_stories.html", design=journey().design,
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
    return Response(write(_rows(), preview=_with_preview()),
                    mimetype=f"{mimetype}; charset=utf-8", headers={
                        "Content-Disposition": f'attachment; filename="stories.{kind}"'})


def _whole(low: int, high: int):
    return ((lambda value: isinstance(value, int) and not isinstance(value, bool)
             and low <= value <= high), f"a whole number from {low} to {high}")


def _abbreviations(value: Any) -> bool:
    return (isinstance(value, list) and all(
        isinstance(v, str) and v.endswith(".") and " " not in v.strip() and v.strip() == v
        for v in value))


PHASE = Phase(
    name="writing",
    state="writing",
    template="writing.html",
    start_label="Start writing",
    enter=begin_story,
    status=story_status,
    design_fields={"writing": {
        "prompt": (_text, "a non-empty string"),
        "instructions": (_text, "a non-empty string"),
        "example": (_text, "a non-empty string, one sentence per line"),
        "min_sentences": _whole(2, MAX_SENTENCES),
        "max_sentences": _whole(2, MAX_SENTENCES),
        "max_sentence_chars": _whole(10, 1000),
        "abbreviations": (_abbreviations, "a list of words ending in '.', e.g. ['Dr.']"),
    }},
    settings=writing_settings,
    blueprints=(participant_bp, researcher_bp),
    researcher_links=(("Stories (list and exports)", "stories.stories_page"),),
)
