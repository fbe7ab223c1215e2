"""The writing phase over HTTP (Flask's test client): the journey through it alone and
beside the comparisons, the draft that survives a reload and another device, every kind of
bad input refused with nothing changed, and the researcher's list and exports."""

from __future__ import annotations

import hashlib
import hmac
import json

import pytest
from sqlalchemy import select, text

from agents.story_learning.reading import read_stories_text
from study_server import create_app
from study_server.phases.writing.storage import stories
from study_server.storage.db import create_study_engine, write_transaction
from study_server.storage.schema import metadata

STORY = ["Sam woke up with a cough.", "Sam walked to the clinic.", "Dr. Lee examined Sam.",
         "Sam bought the medicine at the pharmacy.", "Sam went home."]
WRITING = {"study": {"phases": ["writing"]}}


def to_writing(person) -> None:
    assert person.form("/consent", choice="agree").status_code == 303
    assert person.form("/begin").status_code == 303


def draft(person, lines, revision):
    return person.post_json("/api/story/draft", {"lines": lines, "revision": revision})


def submit(person, lines):
    return person.post_json("/api/story/submit", {"lines": lines})


def researcher(app, kit):
    client = app.test_client()
    assert kit.log_in(client).status_code == 303
    return client


def test_a_writing_study_from_consent_to_the_completion_code(make_app, kit):
    app = make_app(**WRITING)
    client = app.test_client()
    person = kit.Participant(client, "?PROLIFIC_PID=writer01")
    assert "Start writing" not in client.get("/study").get_data(as_text=True)
    assert person.form("/consent", choice="agree").status_code == 303
    assert "Start writing" in client.get("/study").get_data(as_text=True)
    assert person.form("/begin").status_code == 303
    state = person.state()
    assert (state["state"], state["phase"], state["phases"]) == ("writing", "writing",
                                                                ["writing"])
    page = client.get("/study").get_data(as_text=True)
    assert 'data-phase="writing"' in page and "Sam woke up with a fever." in page
    story = client.get("/api/story").get_json()
    assert (story["lines"], story["revision"], story["submitted"]) == ([], 0, False)
    assert story["limits"] == {"min_sentences": 5, "max_sentences": 30,
                               "max_sentence_chars": 120, "abbreviations": [
                                   "Dr.", "Mr.", "Mrs.", "Ms.", "St.", "Prof.", "Jr.", "Sr.",
                                   "e.g.", "i.e."], "min_words": 2}
    assert draft(person, STORY[:2], 0).get_json() == {"saved": True, "revision": 1}
    assert draft(person, [*STORY[:3], ""], 1).get_json()["revision"] == 2
    # a reload, and another device with the same session cookie, see the same draft
    assert client.get("/api/story").get_json()["lines"] == [*STORY[:3], ""]
    other = app.test_client()
    other.set_cookie("study_session", client.get_cookie("study_session").value)
    assert other.get("/api/story").get_json()["lines"] == [*STORY[:3], ""]
    response = submit(person, STORY)
    assert response.status_code == 200
    assert response.get_json() == {"stored": True, "repeated": False, "next": "/study"}
    state = person.state()
    assert (state["state"], state["code"]) == ("completed", "PHARMACY-DONE")
    assert state["story"] == {"submitted": True, "sentences": 5}
    assert "PHARMACY-DONE" in client.get("/study").get_data(as_text=True)
    (row,) = kit.rows(app, select(stories))
    assert row.sentences == STORY and row.submitted_at is not None
    assert row.design_sha256 == app.extensions["quixote"].design.sha256


@pytest.mark.parametrize("order", [["comparisons", "writing"], ["writing", "comparisons"]])
def test_phases_run_in_the_designs_order(make_app, kit, order):
    app = make_app(study={"phases": order})
    person = kit.Participant(app.test_client())
    to_writing(person)
    for phase in order:
        state = person.state()
        assert state["phase"] == phase
        assert state["code"] is None
        if phase == "writing":
            assert submit(person, STORY).status_code == 200
        else:
            assert len(kit.walk(person)) == 3
    state = person.state()
    assert (state["state"], state["phase"], state["answered"]) == ("completed", None, 3)
    assert state["story"]["submitted"] is True


def test_leaving_while_writing_gives_the_early_code_and_keeps_the_draft(make_app, kit):
    app = make_app(study={"phases": ["comparisons", "writing"]})
    person = kit.Participant(app.test_client())
    to_writing(person)
    kit.walk(person)
    assert draft(person, STORY[:2], 0).status_code == 200
    assert person.form("/leave").status_code == 303
    state = person.state()
    assert (state["state"], state["code"]) == ("ended_early", "PHARMACY-EARLY")
    page = " ".join(person.client.get("/study").get_data(as_text=True).split())
    assert "the answers you gave (3) will be used" in page
    assert draft(person, STORY[:3], 1).status_code == 409
    assert submit(person, STORY).status_code == 409
    listed = researcher(app, kit).get("/researcher/stories.json").get_json()["stories"]
    assert [(s["state"], s["sentences"]) for s in listed] == [("ended_early", STORY[:2])]
    assert researcher(app, kit).get("/researcher/stories.txt").get_data(as_text=True) == ""


def test_the_writing_routes_refuse_outside_the_phase(make_app, kit):
    app = make_app()  # comparisons only
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    assert app.test_client().get("/researcher/stories.txt").status_code == 404
    assert person.client.get("/api/story").status_code == 404
    app = make_app(**WRITING)
    person = kit.Participant(app.test_client())
    response = draft(person, STORY, 0)  # no session is written before the consent answer
    assert response.status_code == 400
    assert "no study session in this browser" in response.get_json()["error"]
    assert person.form("/consent", choice="agree").status_code == 303
    response = draft(person, STORY, 0)
    assert response.status_code == 409
    assert "not allowed in state 'instructions'" in response.get_json()["error"]


LONG = "Sam " + "walked " * 20 + "home."
BAD = [
    ("draft", "not a list", 400, "lines 'not a list' are not valid; expected a list"),
    ("draft", [STORY[0], 7], 400, "expected a list of strings"),
    ("draft", [STORY[0], LONG], 400, f"line 2 has {len(LONG)} characters; expected at most 120"),
    ("draft", ["Sam woke up.\nSam went out."], 400, "line 1 holds a line break"),
    ("draft", [""] * 31, 400, "the draft has 31 lines; expected at most 30"),
    ("submit", [], 400, "the story has 0 sentences; expected at least 5"),
    ("submit", ["  ", ""], 400, "the story has 0 sentences; expected at least 5"),
    ("submit", [STORY[0]], 400, "the story has 1 sentence; expected at least 5"),
    ("submit", [*STORY[:4], LONG], 400, "line 5 has"),
    ("submit", [" ".join(STORY)] * 5, 400, "line 1 has 129 characters"),  # a pasted wall
    ("submit", [*STORY[:4], "Sam paid. Sam went home."], 400,
     "line 5 ('Sam paid. Sam went home.') holds more than one sentence"),
    # junk is no story: each class of line that is not a sentence, named by its line
    ("submit", ["."] * 5, 400, "line 1 ('.') has no letters"),
    ("submit", ["a"] * 5, 400, "line 1 ('a') has 1 word; expected a sentence of at least 2"),
    ("submit", ["\u3164"] * 5, 400, "line 1 ('\\u3164') has no letters"),
    ("submit", ["\u0301"] * 5, 400, "line 1 ('\\u0301') has no letters"),
    ("submit", ["\u200b"] * 5, 400, "the story has 0 sentences; expected at least 5"),
    ("submit", [*STORY[:2], "", "###", *STORY[2:]], 400,
     "line 4 ('###') is '###', the story separator of the numbered export"),
    ("submit", [*STORY[:4], "\u200b###\u200b"], 400, "line 5 ('###') is '###'"),
]


@pytest.mark.parametrize(("route", "lines", "status", "message"), BAD)
def test_bad_stories_are_refused_saying_why_and_change_nothing(make_app, kit, route, lines,
                                                              status, message):
    app = make_app(**WRITING)
    person = kit.Participant(app.test_client())
    to_writing(person)
    before = kit.snapshot(app)
    response = draft(person, lines, 0) if route == "draft" else submit(person, lines)
    assert response.status_code == status
    assert message in response.get_json()["error"]
    assert kit.snapshot(app) == before


def test_bad_revisions_and_stale_windows_are_refused(make_app, kit):
    app = make_app(**WRITING)
    person = kit.Participant(app.test_client())
    to_writing(person)
    for revision in (None, -1, True, "1", 1.0):
        response = draft(person, STORY, revision)
        assert response.status_code == 400
        assert f"revision {revision!r} is not valid" in response.get_json()["error"]
    assert draft(person, STORY[:1], 0).status_code == 200
    before = kit.snapshot(app)
    response = draft(person, STORY[:2], 0)  # a window that did not see revision 1
    assert response.status_code == 409
    assert "changed in another window (revision 1, not 0)" in response.get_json()["error"]
    assert kit.snapshot(app) == before
    assert person.post_json("/api/story/draft", ["x"]).status_code == 400


def test_a_second_submission_is_refused_and_the_first_stands(make_app, kit):
    app = make_app(**WRITING)
    person = kit.Participant(app.test_client())
    to_writing(person)
    assert submit(person, STORY).status_code == 200
    assert submit(person, STORY).get_json()["repeated"] is True  # a retry of the same one
    before = kit.snapshot(app)
    response = submit(person, [*STORY[:4], "Sam stayed at the pharmacy."])
    assert response.status_code == 409
    assert "already submitted; the first submission stands" in response.get_json()["error"]
    assert draft(person, STORY[:2], 1).status_code == 409
    assert kit.snapshot(app) == before
    (row,) = kit.rows(app, select(stories))
    assert row.sentences == STORY


def test_markup_is_stored_as_text_and_shown_escaped_control_characters_dropped(make_app,
                                                                              kit):
    app = make_app(**WRITING)
    person = kit.Participant(app.test_client())
    to_writing(person)
    written = ['<script>alert("x")</script> Sam woke up.', "Sam\twalked\x00 to the\x07 cl\ud800inic.",
               "Sam & Dr. Lee talked.", "Sam bought 'medicine'.", "Sam went home\u200b."]
    assert submit(person, written).status_code == 200
    (row,) = kit.rows(app, select(stories))
    assert row.sentences == ['<script>alert("x")</script> Sam woke up.',
                             "Sam walked to the clinic.", "Sam & Dr. Lee talked.",
                             "Sam bought 'medicine'.", "Sam went home."]
    page = researcher(app, kit).get("/researcher/stories").get_data(as_text=True)
    assert "&lt;script&gt;alert(&#34;x&#34;)&lt;/script&gt; Sam woke up." in page
    assert "<script>alert" not in page
    exported = researcher(app, kit).get("/researcher/stories.txt").get_data(as_text=True)
    assert exported.splitlines()[0] == '101 <script>alert("x")</script> Sam woke up.'


def test_exports_number_sentences_uniquely_and_stably_and_pseudonymise(make_app, kit):
    app = make_app(**WRITING)
    stories_by_pid = {}
    for index, pid in enumerate(("alpha01", "beta02", "gamma03")):
        person = kit.Participant(app.test_client(), f"?PROLIFIC_PID={pid}")
        to_writing(person)
        lines = [f"Sam took step {step} of errand {index}." for step in range(1, 6 + index)]
        stories_by_pid[pid] = lines
        assert submit(person, lines).status_code == 200
        if pid == "beta02":
            first_export = researcher(app, kit).get("/researcher/stories.txt")
    preview = app.test_client()
    assert kit.log_in(preview).status_code == 303
    csrf = kit.csrf_of(preview.get("/researcher/").get_data(as_text=True))
    assert preview.post("/researcher/preview", data={"csrf_token": csrf}).status_code == 303
    preview.post("/consent", data={"csrf_token": csrf, "choice": "agree"})
    preview.post("/begin", data={"csrf_token": csrf})
    assert preview.post("/api/story/submit", json={"lines": STORY},
                        headers={"X-CSRF-Token": csrf}).status_code == 200

    client = researcher(app, kit)
    text = client.get("/researcher/stories.txt").get_data(as_text=True)
    assert text.startswith(first_export.get_data(as_text=True))  # earlier ids never change
    blocks = text.split("###\n")
    assert blocks[-1] == "" and len(blocks) == 4  # three stories, the preview left out
    ids = [line.split(" ", 1)[0] for line in text.splitlines() if line != "###"]
    assert len(ids) == len(set(ids)) == 5 + 6 + 7
    assert ids[:5] == ["101", "102", "103", "104", "105"] and ids[5] == "201"
    with_preview = client.get("/researcher/stories.txt?preview=include").get_data(as_text=True)
    assert with_preview.startswith(text) and with_preview.count("###") == 4
    assert client.get("/researcher/stories.txt?preview=yes").status_code == 400

    exported = [json.loads(line) for line in client.get("/researcher/stories.jsonl")
                .get_data(as_text=True).splitlines()]
    key = kit.SECRET.encode()
    expected = {hmac.new(key, f"prolific:{pid}".encode(), hashlib.sha256).hexdigest(): lines
                for pid, lines in stories_by_pid.items()}
    assert {story["participant"]: story["sentences"] for story in exported} == expected
    assert [story["id"] for story in exported] == ["1", "2", "3"]
    assert all(pid not in json.dumps(exported) for pid in stories_by_pid)
    (flagged,) = [json.loads(line) for line in client.get(
        "/researcher/stories.jsonl?preview=include").get_data(as_text=True).splitlines()
        if "preview" in json.loads(line)]
    assert flagged["sentences"] == STORY and flagged["preview"] is True
    listed = client.get("/researcher/stories.json").get_json()["stories"]
    assert [s["state"] for s in listed] == ["submitted"] * 4
    overview = client.get("/researcher/").get_data(as_text=True)
    assert 'href="/researcher/stories"' in overview
    assert app.test_client().get("/researcher/stories.jsonl").status_code == 403


WRITTEN = [
    ["Sam woke up \u00e0 l'aube \U0001f912.", 'Sam said "Go." to Dr. Lee.',
     "Sam <i>walked</i> & ran.", "12 pills cost 3.50 dollars, Sam said.", "### Sam went home."],
    ["Сэм проснулся рано.", "山田さんは 病院へ行った。", "Sam didn't pay for the X-ray.",
     "Sam\u200b paid\ufeff the Cafe\u0301.", "  Sam   slept.  ", "Sam left."],
]


def test_exports_read_back_as_the_stories_stored(make_app, kit):
    app = make_app(**WRITING)
    for index, lines in enumerate(WRITTEN):
        person = kit.Participant(app.test_client(), f"?PROLIFIC_PID=reader{index}")
        to_writing(person)
        assert submit(person, lines).status_code == 200
    stored = [row.sentences for row in kit.rows(app, select(stories).order_by(
        stories.c.number))]
    assert stored[1][3:5] == ["Sam paid the Caf\u00e9.", "Sam slept."]  # normalised
    client = researcher(app, kit)
    for kind in ("txt", "jsonl"):
        text = client.get(f"/researcher/stories.{kind}").get_data(as_text=True)
        corpus = read_stories_text(text, f"stories.{kind}")
        assert [[s.text for s in story.sentences] for story in corpus.stories] == stored
    numbered = read_stories_text(client.get("/researcher/stories.txt").get_data(as_text=True),
                                 "stories.txt")
    assert [s.id for s in numbered.stories[0].sentences] == ["101", "102", "103", "104", "105"]


def test_a_numbered_export_that_would_be_misread_is_refused_naming_the_line(make_app, kit):
    app = make_app(**WRITING)
    person = kit.Participant(app.test_client())
    to_writing(person)
    assert submit(person, STORY).status_code == 200
    old = [*STORY[:2], "###", *STORY[2:]]  # as a story stored before the rules could hold
    with write_transaction(app.extensions["quixote"].engine) as connection:
        connection.execute(stories.update().values(sentences=old, draft=old))
    client = researcher(app, kit)
    response = client.get("/researcher/stories.txt")
    assert response.status_code == 409
    assert response.get_json()["error"].startswith(
        "story 1, line 3: sentence 103 is '###', the numbered format's story separator")
    assert "stories.jsonl holds it as stored" in response.get_json()["error"]
    (exported,) = client.get("/researcher/stories.jsonl").get_data(as_text=True).splitlines()
    assert json.loads(exported)["sentences"] == old


def test_stories_are_stored_and_exported_on_postgresql(postgres_url, tmp_path, kit):
    engine = create_study_engine(postgres_url)
    with engine.begin() as connection:  # a clean database for this test
        connection.execute(text("DROP VIEW IF EXISTS answers_export"))
        for table in reversed(metadata.sorted_tables):
            connection.execute(text(f"DROP TABLE IF EXISTS {table.name} CASCADE"))
    engine.dispose()
    design = kit.write_design(tmp_path, **WRITING)
    app = create_app({"DESIGN": design, "INSTANCE_PATH": tmp_path / "i",
                      "DATABASE_URL": postgres_url, "SECRET_KEY": kit.SECRET,
                      "RESEARCHER_TOKEN": kit.TOKEN})
    try:
        written = ["Sam woke up \u00e0 l'aube \U0001f912.", "Sam <i>walked</i>\x00 out.",
                   *STORY[2:]]
        for pid in ("pg1", "pg2"):
            person = kit.Participant(app.test_client(), f"?PROLIFIC_PID={pid}")
            to_writing(person)
            assert draft(person, written[:2], 0).status_code == 200
            assert person.client.get("/api/story").get_json()["lines"] == [
                written[0], "Sam <i>walked</i> out."]
            assert submit(person, written).status_code == 200
            assert submit(person, STORY).status_code == 409
        exported = researcher(app, kit).get("/researcher/stories.txt").get_data(as_text=True)
        assert exported.splitlines()[:2] == [f"101 {written[0]}", "102 Sam <i>walked</i> out."]
        assert exported.splitlines()[6] == "201 " + written[0]
        assert exported.count("###") == 2
    finally:
        app.extensions["quixote"].engine.dispose()


def test_leaving_a_writing_only_study_says_no_more(make_app, kit):
    app = make_app(**WRITING)
    person = kit.Participant(app.test_client())
    to_writing(person)
    assert person.form("/leave").status_code == 303
    page = " ".join(person.client.get("/study").get_data(as_text=True).split())
    assert "You have ended the study early.</p>" in page and "answers" not in page
    assert "PHARMACY-EARLY" in page
