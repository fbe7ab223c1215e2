"""Every step of the participant's journey through the Flask test client."""

from __future__ import annotations

import hashlib
import hmac
import time

import pytest
from sqlalchemy import select

from study_server.phases.comparisons.playback import elapsed_seconds
from study_server.phases.comparisons.steps import unblind
from study_server.phases.comparisons.storage import answers, comparisons
from study_server.storage.tables import sessions


def test_consent_instructions_comparisons_completed(app, kit):
    client = app.test_client()
    person = kit.Participant(client, "?PROLIFIC_PID=5f1a2b3c4d&STUDY_ID=s1&SESSION_ID=x9")
    assert person.state()["state"] == "consent"
    assert "I agree to take part" in client.get("/study").get_data(as_text=True)
    assert person.form("/consent", choice="agree").headers["Location"] == "/study"
    assert person.state()["state"] == "instructions"
    assert "Start the first comparison" in client.get("/study").get_data(as_text=True)
    person.form("/begin")
    state = person.state()
    assert (state["state"], state["index"], state["total"], state["answered"]) == (
        "comparing", 1, 3, 0)
    page = client.get("/study").get_data(as_text=True)
    assert f'data-token="{state["comparison"]}"' in page
    lengths = {}
    for _ in range(3):
        token = person.state()["comparison"]
        lengths[token] = kit.replay_lengths(
            person.client.get(f"/api/comparisons/{token}").get_json())
        kit.walk(person, (("first", "second", "both")[len(lengths) - 1],))
    tokens = list(lengths)
    state = person.state()
    assert (state["state"], state["answered"], state["comparison"]) == ("completed", 3, None)
    assert state["code"] == app.extensions["quixote"].design.completion_code
    assert state["code"] in client.get("/study").get_data(as_text=True)
    rows = kit.rows(app, select(comparisons, answers.c.answer, answers.c.choice).join(
        answers, answers.c.comparison_token == comparisons.c.token)
        .order_by(comparisons.c.position))
    assert [row.token for row in rows] == tokens
    assert sorted(row.condition for row in rows) == ["C1", "C2", "C3"]
    for row in rows:  # the stored choice is the button un-blinded by Quixote's place
        if row.answer == "both":
            assert row.choice == "both"
        else:
            shown_first = "quixote" if row.quixote_position == 1 else "other"
            assert row.choice == (shown_first if row.answer == "first" else
                                  {"quixote": "other", "other": "quixote"}[shown_first])
        assert [row.first_watch_seconds, row.second_watch_seconds] == lengths[row.token]
        assert row.shown_at <= row.first_ended_at
        for side in ("first", "second"):  # the server's own measure, from its own times
            assert getattr(row, f"{side}_server_seconds") == pytest.approx(
                elapsed_seconds(row.shown_at, getattr(row, f"{side}_ended_at")), abs=1e-6)


def test_the_stored_hashes_are_of_the_replays_in_the_order_shown(app, kit, replay_files):
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    token = person.state()["comparison"]
    shown = person.client.get(f"/api/comparisons/{token}").get_json()["replays"]
    (row,) = kit.rows(app, select(comparisons).where(comparisons.c.token == token))
    order = ["quixote", row.other_agent][:: 1 if row.quixote_position == 1 else -1]
    assert row.first_sha256 == replay_files[(order[0], row.condition)]["sha256"]
    assert row.second_sha256 == replay_files[(order[1], row.condition)]["sha256"]
    journey = app.extensions["quixote"]
    assert shown == [journey.stimuli[(agent, row.condition)].view for agent in order]


def test_a_refresh_resumes_at_the_same_comparison(app, kit):
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    kit.walk(person, ("first",))
    second = person.state()["comparison"]
    length = kit.replay_lengths(person.client.get(f"/api/comparisons/{second}").get_json())[0]
    person.post_json(f"/api/comparisons/{second}/ended", {"replay": 1, "watch_seconds": length})
    for _ in range(2):  # reload the page, and come back through the study link
        assert f'data-token="{second}"' in person.client.get("/study").get_data(as_text=True)
        person.client.get("/")
    payload = person.client.get(f"/api/comparisons/{second}").get_json()
    assert (payload["index"], payload["ended"], payload["answer"]) == (2, [True, False], None)


def test_a_new_browser_returns_to_a_session_only_with_all_three_prolific_ids(app, kit):
    link = "?PROLIFIC_PID=abc123&STUDY_ID=st1&SESSION_ID=se1"
    first = kit.Participant(app.test_client(), link)
    first.to_comparisons()
    token = first.state()["comparison"]
    again = kit.Participant(app.test_client(), link)  # a new browser, the same attempt
    assert again.state()["comparison"] == token
    for partial in ("?PROLIFIC_PID=abc123", "?PROLIFIC_PID=abc123&STUDY_ID=st1",
                    "?PROLIFIC_PID=abc123&STUDY_ID=st1&SESSION_ID=other"):
        stranger = kit.Participant(app.test_client(), partial)  # an attempt of its own
        assert (stranger.state()["state"], stranger.state()["comparison"]) == ("consent", None)
        assert stranger.client.get(f"/api/comparisons/{token}").status_code == 400, partial
    other = kit.Participant(app.test_client(), "?PROLIFIC_PID=zzz999")
    assert other.state()["state"] == "consent"
    other.form("/consent", choice="agree")
    rows = kit.rows(app, select(sessions.c.participant, sessions.c.prolific_key))
    assert len(rows) == 2
    expected = hmac.new(kit.SECRET.encode(), b"prolific:abc123", hashlib.sha256).hexdigest()
    assert expected in {row.participant for row in rows}
    assert all("abc123" not in str(tuple(row)) for row in rows)  # the raw id is not stored


def test_declining_consent_ends_without_a_code(app, kit):
    person = kit.Participant(app.test_client())
    person.form("/consent", choice="decline")
    state = person.state()
    assert (state["state"], state["code"]) == ("declined", None)
    assert "chose not to take part" in person.client.get("/study").get_data(as_text=True)
    assert kit.rows(app, select(comparisons)) == []


def test_leaving_early_keeps_the_answers_and_gives_the_early_code(app, kit):
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    kit.walk(person, ("second",))
    assert person.form("/leave").status_code == 303
    state = person.state()
    design = app.extensions["quixote"].design
    assert (state["state"], state["code"], state["answered"]) == ("ended_early", design.early_code, 1)
    assert design.early_code in person.client.get("/study").get_data(as_text=True)
    assert len(kit.rows(app, select(answers))) == 1


def test_leaving_from_the_instructions_also_gives_the_early_code(app, kit):
    person = kit.Participant(app.test_client())
    person.form("/consent", choice="agree")
    person.form("/leave")
    assert person.state()["code"] == app.extensions["quixote"].design.early_code


def test_completion_redirects_to_prolific_only_after_the_last_answer(make_app, kit):
    app = make_app(completion={"redirect_url": "https://example.org/done?cc={code}"})
    person = kit.Participant(app.test_client(), "?PROLIFIC_PID=p1")
    person.to_comparisons()
    kit.walk(person, ("first", "first"))
    assert person.client.get("/study").status_code == 200  # one comparison left
    kit.walk(person, ("first",))
    response = person.client.get("/study")
    assert response.status_code == 303
    assert response.headers["Location"] == "https://example.org/done?cc=PHARMACY-DONE"


def test_preview_is_walked_marked_and_not_counted(app, kit):
    researcher = app.test_client()
    kit.log_in(researcher)
    page = researcher.get("/researcher/").get_data(as_text=True)
    response = researcher.post("/researcher/preview", data={"csrf_token": kit.csrf_of(page)})
    assert response.headers["Location"] == "/study"
    assert "Preview: these answers are marked" in researcher.get("/study").get_data(as_text=True)
    person = kit.Participant.__new__(kit.Participant)
    person.client, person.csrf = researcher, kit.csrf_of(researcher.get("/study").get_data(
        as_text=True))
    person.to_comparisons()
    kit.walk(person, ("first", "second", "both"))
    assert person.state()["state"] == "completed"
    table = researcher.get("/researcher/table1.json").get_json()
    assert sum(sum(row.values()) for row in table["counts"].values()) == 0
    exported = researcher.get("/researcher/answers.json").get_json()
    assert len(exported) == 3 and all(row["preview"] for row in exported)


def test_sequential_layout_and_stimulus_settings_reach_the_page_and_the_answer(make_app, kit):
    app = make_app(stimulus={"layout": "sequential", "playback_speed": 600, "captions": False,
                             "rewatch": False, "step_counter": False})
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    token = person.state()["comparison"]
    assert person.client.get(f"/api/comparisons/{token}").get_json()["stimulus"] == {
        "layout": "sequential", "speed": 600.0, "captions": False, "rewatch": False,
        "step_counter": False}
    assert 'class="comparison sequential"' in person.client.get("/study").get_data(as_text=True)
    kit.walk(person, ("both",))
    (row,) = kit.rows(app, select(answers))
    assert (row.stimulus_layout, row.playback_speed, row.captions, row.rewatch,
            row.step_counter) == ("sequential", 600.0, False, False, False)


def test_unblind_is_the_inverse_of_the_position():
    assert unblind("first", 1) == unblind("second", 2) == "quixote"
    assert unblind("second", 1) == unblind("first", 2) == "other"
    assert unblind("both", 1) == unblind("both", 2) == "both"


@pytest.mark.parametrize(("abandon_after_minutes", "marked_again"), [(30, False), (0.02, True)])
def test_an_answer_marks_the_session_active_at_most_once_a_tenth_of_the_idle_window(
        make_app, kit, abandon_after_minutes, marked_again):
    app = make_app(study={"abandon_after_minutes": abandon_after_minutes})
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    token = person.state()["comparison"]
    person.client.get(f"/api/comparisons/{token}")
    person.watch(token)  # the end reports mark the session (or find it marked just now)
    (before,) = kit.rows(app, select(sessions.c.updated_at))
    time.sleep(0.2)  # longer than a tenth of 0.02 minutes, far shorter than 3 of 30
    assert person.answer(token, "first").status_code == 200
    (after,) = kit.rows(app, select(sessions.c.updated_at))
    assert (after.updated_at > before.updated_at) is marked_again


def test_a_browser_asking_for_an_icon_is_told_there_is_none(app, kit):
    """A browser asks for /favicon.ico on a picture or a JSON refusal opened alone: no
    content, not a 404 (which it logs as a failed load), and no participant session."""
    before = kit.snapshot(app)
    response = app.test_client().get("/favicon.ico")
    assert (response.status_code, response.get_data()) == (204, b"")
    assert kit.snapshot(app) == before
