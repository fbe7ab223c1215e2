"""The workbench in real Chromium, as a researcher uses it: upload stories, merge two
events, remove the mapping of the event whose absence makes the agent steal and see the page
say so, restore it and see the agent buy, train, publish, then open the study with the new
agent in a preview session. And the bad inputs: a file of the wrong kind, a huge upload, an
edit of an event another tab deleted, two tabs editing at once.

``QUIXOTE_SCREENSHOTS=DIR`` saves a screenshot of each page there (the pictures of
docs/workbench.md).
"""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path

import pytest

from study_server.workbench.learning import pipeline_modules

pytestmark = [pytest.mark.browser, pytest.mark.slow]

DATA = Path(__file__).resolve().parents[2] / "agents" / "data"
FREE_TEXT_READY = all(pipeline_modules()[m] for m in ("reading", "clustering"))
CORPORA = [
    pytest.param("stories.jsonl", id="clean-corpus"),
    pytest.param("pharmacy_world_stories.txt", id="free-text", marks=pytest.mark.xfail(
        not FREE_TEXT_READY, strict=True,
        reason="reading and clustering free text (agents.story_learning.reading, "
               ".clustering) are not installed")),
]


def open_page(context):
    page = context.new_page()
    page.problems = []
    page.on("pageerror", lambda error: page.problems.append(f"page error: {error}"))
    return page


def shoot(page, name: str, tmp_path: Path) -> None:
    folder = Path(os.environ.get("QUIXOTE_SCREENSHOTS") or tmp_path)
    folder.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(folder / f"workbench-{name}.png"), full_page=False)


def saved(page, timeout: float = 60_000) -> str:
    """Wait for the reload after an edit; the message it shows."""
    page.wait_for_selector("#message.ok, #message.error", timeout=timeout)
    text = page.text_content("#message")
    assert "error" not in page.get_attribute("#message", "class"), text
    return text


def overview(context, base: str, project: int) -> dict:
    response = context.request.get(f"{base}/researcher/workbench/api/p/{project}")
    assert response.ok, response.text()
    return response.json()


def events_choosing(view: dict, label: str) -> list[str]:
    """The events the mapping sends to ``label``."""
    found = [m["event"] for m in view["learned"]["mapping"] if label in m["choice"]]
    assert found, f"no event maps to {label!r}: {view['learned']['mapping']}"
    return found


def two_to_merge(view: dict) -> tuple[str, str]:
    """Two events a researcher would merge: two told as withdrawing money (the learned
    events of free text split it), else leaving the pharmacy and going home."""
    withdraw = events_choosing(view, "Withdraw money")
    if len(withdraw) >= 2:
        return withdraw[0], withdraw[1]
    return (events_choosing(view, "Go outside Pharmacy")[0],
            events_choosing(view, "Go inside House")[0])


def verdict(page, condition: str) -> str:
    return page.text_content(f'.verdict[data-condition="{condition}"]')


def create_project(page, base: str, name: str) -> int:
    page.goto(f"{base}/researcher/workbench/")
    page.fill('#create input[name="name"]', name)
    page.click('#create button[type="submit"]')
    page.wait_for_url("**/stories")
    return int(page.url.rstrip("/").split("/")[-2])


@pytest.fixture
def researcher(browser, server_process, tmp_path, kit):
    """A server (fast replays) and a browser context logged in as the researcher."""
    design = kit.write_design(tmp_path, stimulus={"playback_speed": 40})
    server = server_process(tmp_path / "workbench.sqlite3", design=design)
    base = f"http://127.0.0.1:{server.port}"
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    kit.log_in_page(context.new_page(), base)
    yield server, base, context
    context.close()


@pytest.mark.parametrize("corpus", CORPORA)
def test_a_researcher_turns_stories_into_a_published_agent(researcher, server_process,
                                                          tmp_path, corpus, kit):
    server, base, context = researcher
    page = open_page(context)
    project = create_project(page, base, "errands")
    page.set_input_files("#file", str(DATA / corpus))
    page.click('#upload button[type="submit"]')
    assert "Saved version 2" in saved(page, timeout=240_000)  # free text: parsing, clustering
    assert page.locator("#stories li").count() > 50
    total = page.locator("#stories li").count()
    page.fill('input[name="q"]', "office")
    page.click('form.row button:has-text("Search")')
    assert "contain office" in page.text_content("#found")
    found = page.locator("#stories li")
    assert 0 < found.count() < total
    assert all("office" in text.lower() for text in found.all_text_contents())
    shoot(page, "stories", tmp_path)

    view = overview(context, base, project)
    clean = corpus == "stories.jsonl"  # the hand-made events: an acceptable agent
    leave, home = two_to_merge(view)
    page.goto(f"{base}/researcher/workbench/p/{project}/events")
    card = page.locator("article.card", has=page.locator(f'h2:text-is("{leave}")'))
    card.locator('form[data-op="merge"] select').select_option(home)
    card.locator('form[data-op="merge"] button').click()
    assert "merge" in saved(page)
    merged = overview(context, base, project)["learned"]
    assert home not in [e["name"] for e in merged["events"]]
    assert [e["size"] for e in merged["events"] if e["name"] == leave] == [
        sum(e["size"] for e in view["learned"]["events"] if e["name"] in (leave, home))]
    shoot(page, "events", tmp_path)

    [withdraw] = events_choosing({"learned": merged}, "Withdraw money")
    page.goto(f"{base}/researcher/workbench/p/{project}/mapping")
    row = page.locator(f'#mapping tr[data-event="{withdraw}"]')
    row.locator('button[name="none"]').click()
    saved(page)
    assert "steals money at the Bank" in verdict(page, "C1")
    for condition in ("C1", "C2", "C3"):
        assert "NOT acceptable" in verdict(page, condition)
        assert "steals money at the Bank" in verdict(page, condition) or not clean
    warning = page.locator(f'#mapping tr[data-event="{withdraw}"] .warning').text_content()
    assert "steals" in warning
    shoot(page, "mapping", tmp_path)
    page.goto(f"{base}/researcher/workbench/p/{project}/agent")
    c1 = page.locator('section.condition[data-condition="C1"]')
    assert "steals money at the Bank" in c1.locator(".problem").text_content()
    assert "Bank: steals money" in c1.locator(".errands").text_content()
    page.wait_for_selector('section[data-condition="C1"] .player svg')
    shoot(page, "agent-steals", tmp_path)

    page.goto(f"{base}/researcher/workbench/p/{project}/mapping")
    page.locator(f'#mapping tr[data-event="{withdraw}"] button[name="proposal"]').click()
    saved(page)
    page.goto(f"{base}/researcher/workbench/p/{project}/agent")
    for condition in ("C1", "C2", "C3"):
        section = page.locator(f'section.condition[data-condition="{condition}"]')
        assert "withdraws money" in section.locator(".errands").text_content()
        # the exact solver's agent buys, from the hand-made events and the learned ones alike
        assert "steals" not in section.text_content()
        assert "NOT" not in verdict(page, condition)
    shoot(page, "agent", tmp_path)

    page.goto(f"{base}/researcher/workbench/p/{project}/graph")
    counts = page.text_content("#counts")
    assert f"{merged['tree_nodes']} nodes" in counts
    if not clean:  # the learned plot graph, drawn by the pipeline
        page.wait_for_selector("#graph")
        assert page.evaluate("document.getElementById('graph').naturalWidth") > 100
    shoot(page, "graph", tmp_path)

    page.goto(f"{base}/researcher/workbench/p/{project}/train")
    # learned from free text, the paper's rule needs more episodes (docs/stories-and-agents.md)
    if not clean:
        page.check('#train input[value="expected_outcomes"]')
    page.click('#train button[type="submit"]')
    saved(page)
    page.wait_for_selector('#jobs tr[data-status="done"]', timeout=180_000)
    outcome = page.text_content("#jobs tr[data-status='done']")
    assert all(f"{c}: acceptable" in outcome for c in ("C1", "C2", "C3")), outcome
    assert "steals" not in outcome
    rule = "expected outcomes" if not clean else "the paper's rule"
    assert f"Q-learning, {rule}, 200,000 episodes, seed 0" in outcome
    page.fill('#jobs form[data-action="publish"] input[name="name"]', "wb-errands")
    page.click('#jobs form[data-action="publish"] button')
    note = saved(page)
    assert "Published wb-errands" in note
    shoot(page, "train", tmp_path)
    page.goto(f"{base}/researcher/workbench/p/{project}/versions")
    assert page.locator("#versions tr[data-number]").count() == 5
    page.click('#compare button[type="submit"]')
    page.wait_for_selector("#diff:not([hidden])")
    assert "mapping" in page.text_content("#diff")
    shoot(page, "versions", tmp_path)
    # The clustering, chosen on the plot graph's form: free text is clustered again by the
    # consensus; a clean corpus names its events, and keeps them.
    before = overview(context, base, project)["learned"]
    page.goto(f"{base}/researcher/workbench/p/{project}/graph")
    page.select_option('#thresholds select[name="clustering"]', "consensus")
    page.click('#thresholds button[type="submit"]')
    assert "clustering = consensus" in saved(page, timeout=120_000)
    assert page.input_value('#thresholds select[name="clustering"]') == "consensus"
    agreed = overview(context, base, project)["learned"]
    assert agreed["thresholds"]["clustering"] == "consensus"
    assert (agreed["events"] == before["events"]) == clean
    assert page.problems == []

    # The published design, served: the new agent is compared blind in a preview session.
    design = tmp_path / "instance" / "workbench" / "designs" / "wb-errands.toml"
    assert str(design) in note
    server.stop()
    study = server_process(server.database, design=design)
    base = f"http://127.0.0.1:{study.port}"
    page = open_page(context)
    kit.log_in_page(page, base)
    assert "Quixote vs wb-errands" in page.text_content("#table1")
    [result_file] = sorted((tmp_path / "instance" / "workbench" / "agents").glob(
        "*/result.json"))
    result = json.loads(result_file.read_text())
    published = {r["condition"]: r["sha256"] for r in result["replays"]}
    for _attempt in range(12):  # preview assignment is random over the three agents
        page.goto(f"{base}/researcher/")
        page.click("text=Walk the study (preview)")
        page.click("text=I agree to take part")
        page.click("text=Start the first comparison")
        page.wait_for_selector("#stage-1 svg")
        with sqlite3.connect(server.database) as connection:
            rows = connection.execute(
                "SELECT c.condition, c.first_sha256, c.second_sha256 FROM comparisons c "
                "JOIN sessions s ON s.id = c.session_id WHERE s.preview AND "
                "c.other_agent = 'wb-errands'").fetchall()
        if rows:
            break
    assert rows, "no preview session compared the published agent"
    assert all(published[c] in (first, second) for c, first, second in rows)
    html = page.content()
    assert "wb-errands" not in html and "errands" not in page.url  # still blind
    assert page.problems == []


def test_bad_input_and_two_tabs_are_refused_with_reasons(researcher, tmp_path):
    _server, base, context = researcher
    page = open_page(context)
    project = create_project(page, base, "bad input")
    page.set_input_files("#file", files=[{"name": "picture.png", "mimeType": "image/png",
                                          "buffer": b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR"}])
    page.click('#upload button[type="submit"]')
    page.wait_for_selector("#message.error")
    assert "not UTF-8 text (byte offset 0)" in page.text_content("#message")
    page.set_input_files("#file", files=[{"name": "huge.txt", "mimeType": "text/plain",
                                          "buffer": b"I went home.\n" * 200_000}])
    page.click('#upload button[type="submit"]')
    page.wait_for_selector("#message.error")
    assert "at most 2097152 bytes" in page.text_content("#message")
    lines = (DATA / "stories.jsonl").read_text().splitlines()
    broken = [*lines[:4], '{"story": 5, "events": "not a list"}', *lines[5:10]]
    page.fill('#paste textarea', "\n".join(broken))
    page.click('#paste button[type="submit"]')
    page.wait_for_selector("#message.error")
    assert "line 5" in page.text_content("#message")
    shoot(page, "error", tmp_path)
    page.fill('#paste textarea', "\n".join(lines))
    page.click('#paste button[type="submit"]')
    assert "Saved version 2" in saved(page)

    first, second = open_page(context), open_page(context)
    for tab in (first, second):
        tab.goto(f"{base}/researcher/workbench/p/{project}/events")
    card = second.locator("article.card", has=second.locator('h2:text-is("Leave Bank")'))
    card.locator('form[data-op="discard"] button').click()
    assert "discard" in saved(second)
    stale = first.locator("article.card", has=first.locator('h2:text-is("Leave Bank")'))
    stale.locator('form[data-op="rename"] input[name="name"]').fill("Exit the bank")
    stale.locator('form[data-op="rename"] button').click()
    first.wait_for_selector("#message.error")
    refused = first.text_content("#message")
    assert "not applied" in refused and "Leave Bank" in refused and "version 3" in refused
    other = first.locator("article.card", has=first.locator('h2:text-is("Go Home")'))
    other.locator('form[data-op="rename"] input[name="name"]').fill("Return home")
    other.locator('form[data-op="rename"] button').click()
    note = saved(first)
    assert "version 4" in note and "applied to version 3" in note
    names = [h.text_content() for h in first.locator("article.card h2").all()]
    assert "Return home" in names and "Leave Bank" not in names and "Go Home" not in names
    assert first.problems == [] and second.problems == []
