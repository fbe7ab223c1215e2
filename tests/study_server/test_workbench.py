"""The workbench without a browser: versions and concurrent edits (SQLite and PostgreSQL),
event edits, the stage cache, the exact solver's verdict cross-checked against the
missing-information experiment, the JSON API's refusals, the command line, publishing."""

from __future__ import annotations

import io
import json
import re
import threading
from pathlib import Path

import pytest

from study_server.storage.db import create_study_engine
from study_server.storage.schema import init_db
from study_server.workbench.event_edits import EditError, apply_event_edit
from study_server.workbench.learning import StoryError, Workbench
from study_server.workbench.project import apply_edit, empty_state
from study_server.workbench.store import Conflict, WorkbenchStore

pytestmark = pytest.mark.slow

DATA = Path(__file__).resolve().parents[2] / "agents" / "data"
CLEAN = (DATA / "stories.jsonl").read_text()


@pytest.fixture(scope="module")
def workbench():
    """One derivation (and stage cache) for the module: the scenario is built once."""
    return Workbench()


@pytest.fixture
def store(tmp_path, workbench):
    engine = create_study_engine(f"sqlite:///{tmp_path / 'wb.sqlite3'}")
    init_db(engine)
    yield WorkbenchStore(engine, workbench)
    engine.dispose()


def with_stories(store) -> int:
    project = store.create_project("errands")["id"]
    store.edit(project, 1, {"op": "stories", "text": CLEAN, "format": "auto",
                            "source": "stories.jsonl"})
    return project


def clean_state():
    return apply_edit(empty_state(), {"op": "stories", "text": CLEAN, "format": "auto",
                                      "source": "stories.jsonl"})[0]


# -- versions and concurrency ----------------------------------------------------------
def test_every_edit_is_a_version_that_can_be_compared_and_restored(store):
    project = with_stories(store)
    store.edit(project, 2, {"op": "map", "event": "Withdraw Money", "actions": []})
    store.edit(project, 3, {"op": "rename", "event": "Go Home", "name": "Return home"})
    diff = store.compare(project, 2, 4)
    assert diff["mapping"] == {"Withdraw Money": {"old": None, "new": []}}
    assert diff["event_edits"]["only_new"] == ["rename 'Go Home' to 'Return home'"]
    done = store.edit(project, 4, {"op": "restore", "version": 2})
    assert done["version"] == 5
    assert store.version(project, 5)["state"] == store.version(project, 2)["state"]
    assert [v["number"] for v in store.versions(project)] == [5, 4, 3, 2, 1]
    assert store.compare(project, 2, 5) == {}


def test_a_later_edit_applies_to_the_newer_version_or_is_refused(store):
    project = with_stories(store)
    store.edit(project, 2, {"op": "discard", "event": "Leave Bank"})  # the other tab
    with pytest.raises(Conflict, match=r"version 3 \(discard 'Leave Bank'\) changed Leave "
                                       r"Bank after your version 2"):
        store.edit(project, 2, {"op": "rename", "event": "Leave Bank", "name": "Exit"})
    done = store.edit(project, 2, {"op": "rename", "event": "Go Home", "name": "Home"})
    assert done["rebased"] and "applied to version 3" in done["note"]
    state = store.version(project)["state"]
    assert [e["op"] for e in state["edits"]] == ["discard", "rename"]  # nothing lost
    with pytest.raises(Conflict, match="changed the project|changed stories"):
        store.edit(project, 3, {"op": "stories", "text": CLEAN, "format": "clean"})
        store.edit(project, 3, {"op": "map", "event": "Home", "actions": []})


def test_another_clustering_conflicts_with_the_event_edits_made_before_it(store):
    project = with_stories(store)
    store.edit(project, 2, {"op": "thresholds", "values": {"clustering": "consensus"}})
    with pytest.raises(Conflict, match=r"version 3 \(thresholds clustering = consensus\) "
                                       r"changed clustering after your version 2"):
        store.edit(project, 2, {"op": "rename", "event": "Go Home", "name": "Home"})
    assert store.version(project)["number"] == 3


def test_concurrent_edits_lose_nothing(store):
    project = with_stories(store)
    events = ["Leave House", "Go To Clinic", "Go To Bank", "Go To Pharmacy", "Leave Clinic",
              "Leave Pharmacy"]
    outcomes = []

    def rename(event):
        try:
            outcomes.append(store.edit(project, 2, {"op": "rename", "event": event,
                                                    "name": event + " (renamed)"}))
        except Conflict as error:
            outcomes.append(error)

    threads = [threading.Thread(target=rename, args=(e,)) for e in events]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    applied = [o for o in outcomes if isinstance(o, dict)]
    assert len(applied) == len(events)  # distinct events: every one applies
    assert sorted(o["version"] for o in applied) == list(range(3, 3 + len(events)))
    names = {e.name for e in store.workbench.learn(store.version(project)["state"])
             .clustering.events}
    assert {e + " (renamed)" for e in events} <= names


def test_versions_on_postgresql(postgres_url, workbench):
    engine = create_study_engine(postgres_url)
    init_db(engine)
    store = WorkbenchStore(engine, workbench)
    project = store.create_project(f"pg-{id(store)}")["id"]
    store.edit(project, 1, {"op": "stories", "text": CLEAN, "format": "clean"})
    store.edit(project, 2, {"op": "discard", "event": "Leave Bank"})
    with pytest.raises(Conflict):
        store.edit(project, 2, {"op": "merge", "events": ["Leave Bank", "Go Home"]})
    assert store.version(project)["number"] == 3
    engine.dispose()


def test_bad_edits_are_refused_naming_the_value(store):
    project = with_stories(store)
    with pytest.raises(EditError, match="event 'Nope' does not exist"):
        store.edit(project, 2, {"op": "discard", "event": "Nope"})
    with pytest.raises(EditError, match="not actions of Pharmacy World"):
        store.edit(project, 2, {"op": "map", "event": "Go Home", "actions": ["Fly home"]})
    with pytest.raises(EditError, match="min_event_size = 0.5 is not valid"):
        store.edit(project, 2, {"op": "thresholds", "values": {"min_event_size": 0.5}})
    with pytest.raises(EditError, match=r"clustering = 'median' is not valid; expected one "
                                        r"of \('one-cut', 'consensus'\)"):
        store.edit(project, 2, {"op": "thresholds", "values": {"clustering": "median"}})
    with pytest.raises(EditError, match="base version '2' is not valid"):
        store.edit(project, "2", {"op": "discard", "event": "Go Home"})
    with pytest.raises(StoryError, match="line 2") as error:
        store.edit(project, 2, {"op": "stories", "text": '{"events": [["A", "a."]]}\n{"x": 1}',
                                "format": "clean"})
    assert error.value.line == 2
    assert store.version(project)["number"] == 2


# -- event edits and the stage cache ----------------------------------------------------
def test_event_edits_keep_every_sentence_in_one_place(workbench):
    base = workbench.learn(clean_state()).clustering
    sentences = sorted(s.id for s in base.corpus.sentences())
    bank = next(e for e in base.events if e.name == "Leave Bank")
    edits = [{"op": "merge", "events": ["Leave Pharmacy", "Go Home"], "name": "Home"},
             {"op": "split", "event": "Leave Bank", "name": "Out",
              "sentences": [s.id for s in bank.sentences[:5]]},
             {"op": "move", "sentence": bank.sentences[6].id, "to": "Out"},
             {"op": "discard", "event": "Out"},
             {"op": "move", "sentence": bank.sentences[0].id, "to": "Leave Bank"}]
    clustering = base
    for edit in edits:
        clustering = apply_event_edit(clustering, edit)  # EventClustering checks coverage
        placed = [s.id for e in clustering.events for s in e.sentences]
        placed += [d.sentence.id for d in clustering.discarded]
        assert sorted(placed) == sentences
    sizes = {e.name: len(e.sentences) for e in clustering.events}
    assert sizes["Leave Bank"] == len(bank.sentences) - 5
    assert len(clustering.discarded) == 5
    with pytest.raises(EditError, match="exists already"):
        apply_event_edit(clustering, {"op": "rename", "event": "Home", "name": "Leave Bank"})


def test_an_edit_relearns_only_what_depends_on_it(workbench):
    state = clean_state()
    workbench.learn(state)
    workbench.cache.misses.clear()
    mapped = apply_edit(state, {"op": "map", "event": "Go Home", "actions": ["Go inside House",
                                                                            "Go outside House"]})[0]
    workbench.behaviour(workbench.learn(mapped))
    assert workbench.cache.misses == ["behaviour"]
    workbench.cache.misses.clear()
    renamed = apply_edit(mapped, {"op": "rename", "event": "Go Home", "name": "Home"})[0]
    learned = workbench.learn(renamed)
    assert workbench.cache.misses == ["edit", "order", "propose", "act"]
    assert learned.choices["Home"] == ["Go inside House", "Go outside House"]


def test_the_live_verdict_agrees_with_the_missing_information_experiment(workbench):
    from agents.experiments.jobs import TrainingJob, run_job

    state = apply_edit(clean_state(), {"op": "map", "event": "Withdraw Money",
                                       "actions": []})[0]
    learned = workbench.learn(state)
    assert learned.removed_events == ["Withdraw Money"]
    assert "steals" in learned.stealing_warnings()["Withdraw Money"]
    verdicts = {v.condition: v for v in workbench.behaviour(learned)}
    job = run_job(TrainingJob("missing", "without Withdraw Money", solver="exact",
                              removed_events=("Withdraw Money",)))
    for condition, found in job.conditions.items():
        assert verdicts[condition].acceptable == found["acceptable"] is False
        assert "steals money at the Bank" in verdicts[condition].problem
        assert "Pick up money" in found["problem"]
        stolen_at = next(i for i, s in enumerate(verdicts[condition].view["steps"])
                         if s["caption"] == "Pick up money")
        assert verdicts[condition].first_bad_step == stolen_at
    full = {v.condition: v for v in workbench.behaviour(workbench.learn(clean_state()))}
    assert all(v.acceptable for v in full.values())
    assert "Bank: asks for money, withdraws money" in full["C1"].errands


# -- the HTTP API and publishing ----------------------------------------------------------
@pytest.fixture
def researcher(workbench_researcher):
    return workbench_researcher


def test_the_api_needs_the_token_and_csrf(make_app, researcher):
    app, client, headers = researcher
    stranger = app.test_client()
    assert stranger.get("/researcher/workbench/").status_code == 403
    assert client.post("/researcher/workbench/api/projects", json={"name": "x"}).status_code \
        == 403
    assert client.post("/researcher/workbench/api/projects", json={"name": "x"},
                       headers=headers).status_code == 201


def test_uploads_of_the_wrong_kind_or_too_large_are_refused(researcher):
    _app, client, headers = researcher
    project = client.post("/researcher/workbench/api/projects", json={"name": "u"},
                          headers=headers).get_json()["id"]
    url = f"/researcher/workbench/api/p/{project}/upload"

    def send(data: bytes, name: str):
        return client.post(url, headers=headers, content_type="multipart/form-data",
                           data={"file": (io.BytesIO(data), name), "base": "1"})

    png = send(b"\x89PNG\r\n\x1a\n\x00", "map.png")
    assert png.status_code == 400 and "not UTF-8 text (byte offset 0)" in png.get_json()["error"]
    body = (b'--B\r\nContent-Disposition: form-data; name="file"; filename="huge.txt"\r\n\r\n'
            + b"x" * (3 * 1024 * 1024) + b"\r\n--B--\r\n")  # bytes: no spooled temporary file
    huge = client.post(url, headers=headers, data=body,
                       content_type="multipart/form-data; boundary=B")
    assert huge.status_code == 413 and huge.get_json()["limit"] == 2 * 1024 * 1024
    good = send(CLEAN.encode(), "stories.jsonl")
    assert good.status_code == 200 and good.get_json()["version"] == 2
    stale = client.post(f"/researcher/workbench/api/p/{project}/edit", headers=headers,
                        json={"base": 1, "edit": {"op": "discard", "event": "Go Home"}})
    assert stale.status_code == 409 and "not applied" in stale.get_json()["error"]


def test_a_published_agent_is_compared_blind_in_a_study(researcher, make_app, tmp_path, kit):
    app, client, headers = researcher
    service = app.extensions["workbench"]
    project = service.create("publish")["id"]
    service.edit(project, 1, {"op": "stories", "text": CLEAN, "format": "clean"})
    finished = service.train(project, episodes=200_000, seed=0)
    assert finished["status"] == "done", finished["message"]
    assert all(v["acceptable"] for v in finished["result"]["conditions"].values())
    from agents.mapping import load_mapping

    learned = service.store.workbench.learn(service.store.version(project)["state"])
    written = Path(finished["result"]["folder"], "mapping.toml")
    assert load_mapping(written).triggers == learned.mapping.triggers
    response = client.post(f"/researcher/workbench/api/jobs/{finished['id']}/publish",
                           json={"name": "wb-clean"}, headers=headers)
    assert response.status_code == 201, response.get_json()
    design = Path(response.get_json()["design"])
    again = client.post(f"/researcher/workbench/api/jobs/{finished['id']}/publish",
                        json={"name": "wb-clean"}, headers=headers)
    assert again.status_code == 400 and "published already" in again.get_json()["error"]
    from study_server.design import DesignError, load_design

    assert load_design(design).comparison_agents == ("baseline", "human", "wb-clean")
    study = make_app(study={"comparison_agents": ["wb-clean"]})
    assert ("wb-clean", "C1") in study.extensions["quixote"].stimuli
    with pytest.raises(ValueError, match="no workbench publish made"):
        make_app(study={"comparison_agents": ["wb-unknown"]})
    with pytest.raises(DesignError, match="comparison_agents"):
        make_app(study={"comparison_agents": ["robot"]})
    participant = kit.Participant(study.test_client())
    participant.to_comparisons()
    kit.walk(participant)
    from sqlalchemy import select

    from study_server.phases.comparisons.storage import comparisons

    rows = kit.rows(study, select(comparisons.c.other_agent))
    assert [r[0] for r in rows] == ["wb-clean"] * 3


def test_a_published_design_is_its_source_with_the_agent_added(tmp_path):
    from study_server.design import load_design, parse_design
    from study_server.workbench.publish import published_design_text

    source = tmp_path / "study.toml"
    source.write_text('# my study\n[study]\ntitle = "Say \\"which\\""\n'
                      'comparison_agents = ["human"]  # one agent\n'
                      '[consent]\ntext = """\nLine one.\nLine "two", \\\\ three.\n"""\n')
    design = load_design(source)
    text = published_design_text(design, "wb-x")
    assert "# my study" in text and "# one agent" in text  # the source's comments are kept
    again = parse_design(text)
    assert again.comparison_agents == ("human", "wb-x")
    assert (again.title, again.consent_text) == (design.title, design.consent_text)
    assert published_design_text(again, "wb-x").count("wb-x") == 2  # the title line, the list


def test_the_command_line_does_what_the_pages_do(tmp_path, capsys):
    from quixote.cli import main

    def run(*args, code=0):
        assert main(["workbench", "--instance", str(tmp_path), *args]) == code
        out = capsys.readouterr()
        return out.out + out.err

    assert "project 1" in run("create", "cli")
    assert "version 2" in run("upload", "cli", str(DATA / "stories.jsonl"))
    assert "version 3" in run("map", "cli", "Withdraw Money", "--none")
    agent = json.loads(run("agent", "cli", "--json"))
    assert [c["acceptable"] for c in agent["agent"]] == [False] * 3
    assert all("steals money at the Bank" in c["problem"] for c in agent["agent"])
    refused = run("map", "cli", "Withdraw Money", "--proposal", "--base", "2", code=1)
    assert re.search(r"not applied: version 3 \(Withdraw Money -> no action\) changed "
                     r"Withdraw Money after your version 2", refused)
    assert "version 4: rename" in run("rename", "cli", "Go Home", "Home", "--base", "2")
    # a clean corpus names its events: the clustering setting is kept, and changes none
    before = json.loads(run("show", "cli", "--json"))
    assert "version 5: thresholds clustering = consensus" in run(
        "thresholds", "cli", "--clustering", "consensus")
    after = json.loads(run("show", "cli", "--json"))
    assert after["learned"]["thresholds"]["clustering"] == "consensus"
    assert after["learned"]["events"] == before["learned"]["events"]


def test_bad_training_options_are_refused_and_queue_nothing(researcher):
    app, client, headers = researcher
    service = app.extensions["workbench"]
    project = service.create("options")["id"]
    service.edit(project, 1, {"op": "stories", "text": CLEAN, "format": "clean"})
    url = f"/researcher/workbench/api/p/{project}/train"
    for options, message in ((["warp"], "unknown Q-learning option 'warp'"),
                             ("optimistic", "options 'optimistic' are not valid"),
                             ({"optimistic": True}, "are not valid"),
                             (None, "options None are not valid"),
                             ([1], "options [1] are not valid")):
        response = client.post(url, json={"version": 2, "options": options}, headers=headers)
        assert response.status_code == 400, options
        assert message in response.get_json()["error"]
    assert service.jobs(project) == []
    # the page offers a box for each option the API takes, and no other
    page = client.get(f"/researcher/workbench/p/{project}/train").get_data(as_text=True)
    assert re.findall(r'name="option" value="([a-z_]+)"> ([A-Za-z ]+)</label>', page) == [
        ("expected_outcomes", "Expected outcomes"), ("optimistic", "Optimistic start")]


def test_free_text_trains_an_acceptable_agent_optimistically_and_says_if_it_is_optimal(
        tmp_path, capsys):
    """The shipped free text in the workbench, trained from the command line. Plain
    Q-learning after the paper's 200,000 episodes may or may not reach value iteration's agent
    on a learned tree (a near tie: docs/stories-and-agents.md); whichever it does, the job says so, per condition.
    The optimistic start reaches it, alone or with the expected outcomes, and is
    acceptable."""
    from agents.conditions import Condition
    from quixote.cli import main

    def train(*options):
        code = main(["workbench", "--instance", str(tmp_path), "train", "free", *options])
        return code, json.loads(capsys.readouterr().out)

    assert main(["workbench", "--instance", str(tmp_path), "create", "free"]) == 0
    assert main(["workbench", "--instance", str(tmp_path), "upload", "free",
                 str(DATA / "pharmacy_world_stories.txt")]) == 0
    capsys.readouterr()
    code, plain = train()
    assert code == 0 and plain["status"] == "done"
    optimality = plain["result"]["optimality"]
    assert sorted(optimality) == [c.label for c in Condition]
    differs = [c for c, v in optimality.items() if not v["optimal"]]
    if differs:
        assert f"differs from value iteration's in {', '.join(differs)}" in plain["message"]
    else:
        assert plain["message"].endswith("Q-learning's agent equals value iteration's")
    for options in (("--optimistic",), ("--optimistic", "--expected-outcomes")):
        code, fixed = train(*options)
        assert code == 0 and fixed["message"] == ("trained: acceptable in C1-C3; Q-learning's "
                                                  "agent equals value iteration's"), options
        assert not any("steal" in c["problem"] for c in fixed["result"]["conditions"].values())


def test_an_upload_and_an_edit_say_their_stages_as_they_are_learnt(researcher):
    _app, client, headers = researcher
    project = client.post("/researcher/workbench/api/projects", json={"name": "p"},
                          headers=headers).get_json()["id"]
    url = f"/researcher/workbench/api/p/{project}/progress"
    assert client.get(url).get_json() == {"running": False, "what": None, "stage": None,
                                          "fraction": 0.0, "stages": []}
    upload = client.post(f"/researcher/workbench/api/p/{project}/upload", headers=headers,
                         content_type="multipart/form-data",
                         data={"file": (io.BytesIO(CLEAN.encode()), "stories.jsonl"),
                               "base": "1"})
    assert upload.status_code == 200
    step = client.get(url).get_json()
    assert (step["what"], step["running"], step["fraction"], step["label"]) == (
        "upload", False, 1.0, "done")
    assert step["stages"][:2] == ["read", "cluster"]  # the stories read, then clustered
    rename = client.post(f"/researcher/workbench/api/p/{project}/edit", headers=headers,
                         json={"base": 2, "edit": {"op": "rename", "event": "Go Home",
                                                   "name": "Return home"}})
    assert rename.status_code == 200
    step = client.get(url).get_json()
    assert step["what"] == "edit" and not step["running"]
    assert not {"read", "cluster"} & set(step["stages"])  # the stories' stages found made
    assert client.get("/researcher/workbench/api/p/999/progress").status_code == 404
