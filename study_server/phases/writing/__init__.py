"""The writing phase: the participant writes a story about the task, one simple sentence per
line, as the crowd workers of Li et al. did; the stories are exported for
``quixote stories learn``.

State ``writing``. Design section ``[writing]`` (the prompt, instructions, a worked example,
the limits; see ``default_study.toml``), checked by :mod:`.validation`. On arrival an empty
draft is stored (table ``stories``, :mod:`.storage`); the page (``writing/page.html``,
``static/writing.js``) saves the draft as the participant types; submitting stores the story
and ends the phase (:mod:`.steps`). Its routes (:mod:`.routes`): ``GET /api/story``, ``POST
/api/story/draft``, ``POST /api/story/submit``, and the researcher's ``/researcher/stories``
with its exports.
"""

from __future__ import annotations

from typing import Any

from study_server.design_checks import TEXT, whole_number
from study_server.journey_states import Phase
from study_server.phases.writing.validation import MAX_SENTENCES, writing_settings

__all__ = ["PHASE"]


def _abbreviations(value: Any) -> bool:
    return (isinstance(value, list) and all(
        isinstance(v, str) and v.endswith(".") and " " not in v.strip() and v.strip() == v
        for v in value))


PHASE = Phase(
    name="writing",
    state="writing",
    template="writing/page.html",
    start_label="Start writing",
    design_fields={"writing": {
        "prompt": TEXT,
        "instructions": TEXT,
        "example": (TEXT[0], "a non-empty string, one sentence per line"),
        "min_sentences": whole_number(2, MAX_SENTENCES),
        "max_sentences": whole_number(2, MAX_SENTENCES),
        "max_sentence_chars": whole_number(10, 1000),
        "abbreviations": (_abbreviations, "a list of words ending in '.', e.g. ['Dr.']"),
    }},
    settings=writing_settings,
    researcher_links=(("Stories (list and exports)", "stories.stories_page"),),
)
