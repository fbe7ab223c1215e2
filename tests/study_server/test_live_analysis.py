"""The live report in the researcher's view: what ``quixote analyze`` would write now."""

from __future__ import annotations

import html
import re
import threading
import time
import warnings

import pytest

from analysis.loading import load_answers
from analysis.report import result_sentence
from analysis.settings import load_settings
from analysis.study_analysis import analyze_answers


def researcher(app, kit, tmp_path):
    settings = tmp_path / "quick.toml"
    settings.write_text("[ranking]\nbootstrap = 50\n[participants]\npermutations = 500\n")
    app.config.update(ANALYSIS_SETTINGS=str(settings), POWER_PLAN={
        (agent, condition): 4 for agent in ("baseline", "human")
        for condition in ("C1", "C2", "C3")})
    client = app.test_client()
    assert kit.log_in(client).status_code == 303
    return client, settings


def answer_all(app, kit, people: int, prefix: str = "live") -> None:
    for n in range(people):
        person = kit.Participant(app.test_client(), f"?PROLIFIC_PID={prefix}{n}")
        person.to_comparisons()
        kit.walk(person, ("first", "second", "first"))


def test_the_live_report_is_what_quixote_analyze_writes(app, kit, tmp_path):
    assert app.test_client().get("/researcher/analysis/").status_code == 403
    client, settings = researcher(app, kit, tmp_path)
    empty = client.get("/researcher/analysis/").get_data(as_text=True)
    assert "no answers to analyse (0 rows" in html.unescape(empty)
    assert 'data-source="/researcher/analysis/fragment"' in empty
    answer_all(app, kit, people=6)
    fragment = html.unescape(client.get("/researcher/analysis/fragment").get_data(as_text=True))
    export = tmp_path / "answers.csv"
    export.write_bytes(client.get("/researcher/answers.csv").data)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        expected = analyze_answers(load_answers(export), source=str(export),
                                   settings=load_settings(settings))
    for warning in caught:  # small cells: the same warnings, one line each
        assert f"Warning: {' '.join(str(warning.message).split())}" in fragment
    for test in expected.tests:
        assert result_sentence(test, expected.alpha) in fragment
    assert f"Answers counted: {expected.evaluations} from 6 participants." in fragment
    for agent in expected.ranking:
        assert f"{agent.strength:+.2f}" in fragment
    # progress: six answers per comparison agent spread over the conditions, plan of 4
    progress = client.get("/researcher/analysis/progress.json").get_json()
    cells = {(c["comparison"], c["condition"]): c for c in progress["progress"]}
    counted = expected.counts.groupby(["comparison", "condition"])["count"].sum()
    for (agent, condition), n in counted.items():
        assert cells[(agent, condition)]["answers"] == n
        assert cells[(agent, condition)]["share"] == min(1.0, n / 4)
    assert progress["analysis"]["ranking"] == expected.ranking.to_json()
    assert len(re.findall(r"<progress ", fragment)) == 6
    for name in re.findall(r'alt="([^"]+)"', fragment):
        figure = client.get(f"/researcher/analysis/figure/{name}.svg")
        assert figure.status_code == 200 and figure.mimetype == "image/svg+xml"
        assert b"<svg" in figure.data[:400]
    assert client.get("/researcher/analysis/figure/robot.svg").status_code == 404


def test_the_report_follows_new_answers(app, kit, tmp_path):
    client, _ = researcher(app, kit, tmp_path)
    answer_all(app, kit, people=2)
    before = client.get("/researcher/analysis/progress.json").get_json()
    answer_all(app, kit, people=1, prefix="late")
    after = client.get("/researcher/analysis/progress.json").get_json()
    assert (after["analysis"]["evaluations"], before["analysis"]["evaluations"]) == (9, 6)
    assert sum(c["answers"] for c in after["progress"]) == 9
    overview = client.get("/researcher/").get_data(as_text=True)
    assert 'href="/researcher/analysis/"' in overview


@pytest.mark.browser
def test_the_live_report_refreshes_in_chromium(app, kit, tmp_path, browser):
    from werkzeug.serving import make_server

    client, _ = researcher(app, kit, tmp_path)
    app.config["LIVE_REFRESH_SECONDS"] = 1
    server = make_server("127.0.0.1", 0, app, threaded=True)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        context = browser.new_context()
        page = context.new_page()
        problems = []
        page.on("console", lambda message: message.type == "error"
                and problems.append(message.text))
        page.on("pageerror", lambda error: problems.append(str(error)))
        base = f"http://127.0.0.1:{server.server_port}"
        kit.log_in_page(page, base)
        page.goto(f"{base}/researcher/analysis/")
        assert "no answers to analyse" in page.inner_text("#no-analysis")
        answer_all(app, kit, people=4)
        tests = client.get("/researcher/analysis/progress.json").get_json()["analysis"]["tests"]
        assert len(tests) > 0
        # A refresh while the answers were being stored shows fewer verdicts: wait for one
        # that shows them all (polled, as the figures below).
        deadline = time.monotonic() + 15
        while (page.locator("#verdicts li").count() != len(tests)
               and time.monotonic() < deadline):
            page.wait_for_timeout(100)
        assert page.locator("#verdicts li").count() == len(tests)
        page.wait_for_selector("img.figure")
        # Wait for every figure to load: polled from here, because the page's CSP forbids the
        # string evaluation wait_for_function uses while a predicate is still false.
        deadline = time.monotonic() + 15
        while (not page.evaluate("[...document.images].every(i => i.complete)")
               and time.monotonic() < deadline):
            page.wait_for_timeout(100)
        assert all(page.evaluate("[...document.images].map(i => i.naturalWidth > 0)"))
        assert problems == []  # a CSP violation (inline style, say) is a console error
        context.close()
    finally:
        server.shutdown()
        thread.join(timeout=5)


@pytest.fixture
def locality_replays(tmp_path, replay_dir):
    """The test replays plus real locality-agent replays (exact solution), one folder."""
    import hashlib
    import json
    import shutil

    from agents.policies import train_policy
    from agents.rollout import rollout
    from agents.scenario import Scenario
    from replays.recording import replay_from_rollout
    from replays.replay_format import write_replay

    folder = tmp_path / "replays"
    shutil.copytree(replay_dir, folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    scenario = Scenario()
    policy = train_policy(scenario, "locality", solver="exact")
    for condition in ("C1", "C2", "C3"):
        run = rollout(policy, condition, scenario.tree, scenario.mapping)
        path = write_replay(replay_from_rollout(run, scenario.world_map, seed=0,
                                                policy_hash=None,
                                                created_at="2026-01-01T00:00:00Z"),
                            folder / f"locality-{condition}.json")
        manifest["replays"].append({"agent": "locality", "condition": condition,
                                    "file": path.name,
                                    "sha256": hashlib.sha256(path.read_bytes()).hexdigest()})
    (folder / "manifest.json").write_text(json.dumps(manifest))
    return folder


def test_the_live_report_shows_a_further_comparison_agent(make_app, kit, tmp_path,
                                                          locality_replays):
    app = make_app(config={"REPLAYS": str(locality_replays)},
                   study={"comparison_agents": ["baseline", "human", "locality"]})
    client, settings = researcher(app, kit, tmp_path)
    answer_all(app, kit, people=6)
    fragment = html.unescape(client.get("/researcher/analysis/fragment").get_data(as_text=True))
    export = tmp_path / "answers.csv"
    export.write_bytes(client.get("/researcher/answers.csv").data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = analyze_answers(load_answers(export), source=str(export),
                                   settings=load_settings(settings))
    assert "locality" in set(load_answers(export)["comparison"])
    assert "Quixote vs Locality" in fragment
    locality = [t for t in expected.tests if t.comparison == "locality"]
    assert locality
    for test in locality:
        assert result_sentence(test, expected.alpha) in fragment
    assert "locality" in {a.agent for a in expected.ranking}
    for agent in expected.ranking:
        assert f"{agent.strength:+.2f}" in fragment
    assert 'alt="shares_locality"' in fragment
    figure = client.get("/researcher/analysis/figure/shares_locality.svg")
    assert figure.status_code == 200 and b"<svg" in figure.data[:400]
    # the power plan covers the paper's cells only: the locality cells say so
    progress = client.get("/researcher/analysis/progress.json").get_json()["progress"]
    assert {c["planned"] for c in progress if c["comparison"] == "locality"} == {None}
    assert "no plan" in fragment


def at_once(clients, url):
    """Every client's GET of ``url``, all started together, each in a thread of its own;
    what a request raised is returned in place of its reply."""
    start = threading.Barrier(len(clients))
    replies = [None] * len(clients)

    def get(index, client):
        start.wait()
        try:
            replies[index] = client.get(url)
        except Exception as error:  # noqa: BLE001 - returned, and failed on by the caller
            replies[index] = error

    threads = [threading.Thread(target=get, args=pair) for pair in enumerate(clients)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=60)
    return replies


def test_concurrent_refreshes_each_get_the_report_and_its_warnings(app, kit, tmp_path):
    """Several researchers' pages refreshing at once, while answers arrive: every refresh
    gets the report with its warnings. The warnings are recorded through a process-wide
    filter, which one refresh must not undo under another (under this suite's filter, which
    makes a warning an error, that would be a 500)."""
    researcher(app, kit, tmp_path)
    clients = [app.test_client() for _ in range(4)]
    for client in clients:
        assert kit.log_in(client).status_code == 303
    for round_ in range(4):
        answer_all(app, kit, people=1, prefix=f"round{round_}-")
        replies = at_once(clients, "/researcher/analysis/progress.json")
        assert [getattr(r, "status_code", r) for r in replies] == [200] * len(clients)
        said = [r.get_json()["warnings"] for r in replies]
        assert said[0] and all(s == said[0] for s in said), said
        assert [r.get_json()["analysis"]["evaluations"] for r in replies] == (
            [3 * (round_ + 1)] * len(clients))


def wait_for_report(reports, answers: int, seconds: float = 60):
    """The background's report of ``answers`` answers, once it has made it."""
    deadline = time.monotonic() + seconds
    while (reports.latest_key()[0] if reports.latest_key() else -1) != answers:
        assert time.monotonic() < deadline, f"no report of {answers} answers was made"
        time.sleep(0.05)


def test_in_the_background_the_report_is_made_as_answers_arrive(make_app, kit, tmp_path,
                                                                 request):
    from study_server.routes.live_analysis import reports

    app = make_app(config={"LIVE_REPORT_BACKGROUND": True, "LIVE_REPORT_INTERVAL": 0.05})
    client, _ = researcher(app, kit, tmp_path)  # the first request starts the background
    with app.app_context():
        kept = reports()
    request.addfinalizer(kept.stop)
    assert kept.running()
    answer_all(app, kit, people=2)
    wait_for_report(kept, 6)  # made with no visit
    made = kept.made
    for _ in range(2):  # read from the cache, keyed by the answers: nothing made again
        page = client.get("/researcher/analysis/").get_data(as_text=True)
        assert "Answers counted: 6 from 2 participants." in page
        assert client.get("/researcher/analysis/figure/ranking.svg?v=6").status_code == 200
    assert kept.made == made
    answer_all(app, kit, people=1, prefix="late")
    wait_for_report(kept, 9)  # answers arrived: made again, at most once per new answer
    after = kept.made         # (the background may see the three one by one, or together)
    assert made + 1 <= after <= made + 3
    assert "Answers counted: 9 from 3 participants." in client.get(
        "/researcher/analysis/fragment").get_data(as_text=True)
    assert kept.made == after  # the visit read the report made


def test_a_visit_reads_the_latest_report_and_is_told_what_came_after(make_app, kit,
                                                                     tmp_path, request):
    from study_server.routes.live_analysis import reports

    app = make_app(config={"LIVE_REPORT_BACKGROUND": True, "LIVE_REPORT_INTERVAL": 3600})
    with app.app_context():
        kept = reports()
    request.addfinalizer(kept.stop)
    answer_all(app, kit, people=2)  # participants' requests: no background yet
    assert not kept.running() and kept.made == 0
    client, _ = researcher(app, kit, tmp_path)  # the researcher's first request: its first
    assert kept.running()                        # round makes the report of 6, then waits
    wait_for_report(kept, 6)
    answer_all(app, kit, people=1, prefix="late")
    fragment = client.get("/researcher/analysis/fragment").get_data(as_text=True)
    assert "Answers counted: 6 from 2 participants." in fragment
    assert "3 newer answers arrived after this report was made" in fragment
    assert client.get("/researcher/analysis/progress.json").get_json()["answers"] == 6
