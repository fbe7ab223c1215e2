"""A participant writes a story in a real browser (Debian's chromium through Playwright):
typing with Enter between sentences, a pasted text split into sentences, a pasted wall
refused, lines moved and deleted, a reload in the middle, a second device with the same
session whose edit the first window is then shown, the submission and the completion code. Then a dozen more participants submit
stories of the project's free-text corpus over HTTP, and ``quixote stories learn`` reads the
researcher's numbered export."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

from agents.story_learning.reading import read_stories

pytestmark = pytest.mark.browser

NUMBERED_LINE = re.compile(r"(\d+) (\S.*)")
CORPUS = Path(__file__).parents[2] / "agents" / "data" / "pharmacy_world_stories.txt"
MORE_STORIES = 12


@pytest.fixture
def writing_server(tmp_path, server_process, kit):
    design = kit.write_design(tmp_path, study={"phases": ["writing"]},
                              writing={"min_sentences": 4, "max_sentences": 20})
    return server_process(tmp_path / "writing.sqlite3", design=design)


def open_page(browser, viewport=None):
    context = browser.new_context(viewport=viewport or {"width": 1000, "height": 900})
    page = context.new_page()
    page.problems = []
    page.on("pageerror", lambda error: page.problems.append(f"page error: {error}"))
    return context, page


def lines_of(page) -> list[str]:
    return page.eval_on_selector_all("#lines input", "inputs => inputs.map(i => i.value)")


def paste(page, text: str) -> None:
    """A paste into the focused line, as the clipboard would deliver it."""
    page.evaluate("""text => {
        const data = new DataTransfer();
        data.setData("text/plain", text);
        document.activeElement.dispatchEvent(new ClipboardEvent("paste",
            {clipboardData: data, bubbles: true, cancelable: true}));
    }""", text)


def wait_saved(page) -> None:
    page.wait_for_selector('#main[data-saved="true"]', timeout=10_000)


def export(port: int, kind: str, token: str) -> str:
    request = urllib.request.Request(f"http://127.0.0.1:{port}/researcher/stories.{kind}",
                                     headers={"Authorization": f"Bearer {token}"})
    with urllib.request.urlopen(request, timeout=30) as response:
        return response.read().decode("utf-8")


def read_numbered(text: str) -> list[list[tuple[int, str]]]:
    """The numbered format by its definition: ``<id> <sentence>`` lines, each story ended
    by a line ``###``, ids unique."""
    stories, current = [], []
    for line in text.splitlines():
        if line == "###":
            stories.append(current)
            current = []
            continue
        found = NUMBERED_LINE.fullmatch(line)
        assert found, f"not a numbered line: {line!r}"
        current.append((int(found.group(1)), found.group(2)))
    assert current == [], "the last story is not ended by ###"
    ids = [i for story in stories for i, _ in story]
    assert len(ids) == len(set(ids))
    return stories


def test_a_participant_writes_a_story_in_chromium(browser, writing_server, kit, tmp_path,
                                                  http_participant):
    base = f"http://127.0.0.1:{writing_server.port}"
    context, page = open_page(browser)
    page.goto(f"{base}/?PROLIFIC_PID=writer01&STUDY_ID=s&SESSION_ID=t")
    page.click("text=I agree to take part")
    page.click("text=Start writing")
    page.wait_for_selector('#main[data-ready="true"]')
    assert "Sam woke up with a fever." in page.text_content(".example")
    assert page.text_content("#count").startswith("0 sentences (between 4 and 20).")
    assert page.is_disabled("#submit")

    page.click('input[aria-label="Sentence 1"]')
    page.keyboard.type("Sam woke up with a cough.")
    page.keyboard.press("Enter")
    page.keyboard.type("Sam went to the bank.")
    page.keyboard.press("Enter")
    paste(page, "Sam walked to the clinic. Dr. Lee examined Sam.\nSam paid <b>cash</b> & left.")
    assert lines_of(page) == ["Sam woke up with a cough.", "Sam went to the bank.",
                              "Sam walked to the clinic.", "Dr. Lee examined Sam.",
                              "Sam paid <b>cash</b> & left."]
    paste(page, "Sam " + "walked and " * 30 + "stopped.")  # a wall: refused, nothing changes
    assert "Not pasted: it has a sentence of" in page.text_content("#error")
    assert len(lines_of(page)) == 5
    page.click('button[aria-label="Move down sentence 2"]')  # the bank after the clinic
    for junk, problem in (("###", "Not a sentence: write it in words."),
                          ("\u3164\u3164", "Not a sentence: write it in words."),
                          ("Sam", "a sentence has at least 2 words")):
        page.click("#add-line")  # not a sentence: said on its line, and no submitting
        page.keyboard.type(junk)
        assert problem in page.text_content("#lines li:nth-child(6) .problem")
        assert page.is_disabled("#submit")
        page.click('button[aria-label="Delete sentence 6"]')
    assert page.is_enabled("#submit")
    page.click("#add-line")
    page.keyboard.type("Sam danced.")
    page.click('button[aria-label="Delete sentence 6"]')
    expected = ["Sam woke up with a cough.", "Sam walked to the clinic.",
                "Sam went to the bank.", "Dr. Lee examined Sam.", "Sam paid <b>cash</b> & left."]
    assert lines_of(page) == expected
    assert page.text_content("#count").startswith("5 sentences")
    assert page.is_enabled("#submit")
    # the markup is text in the page: no <b> element was made
    assert page.locator("#lines b").count() == 0
    wait_saved(page)

    page.reload()  # in the middle: the saved draft comes back
    page.wait_for_selector('#main[data-ready="true"]')
    assert lines_of(page) == expected
    second, other = open_page(browser, {"width": 390, "height": 800})  # another device
    second.add_cookies(context.cookies())
    other.goto(f"{base}/study")
    other.wait_for_selector('#main[data-ready="true"]')
    assert lines_of(other) == expected
    overflow = other.evaluate("document.documentElement.scrollWidth - window.innerWidth")
    assert overflow <= 0
    other.click('input[aria-label="Sentence 5"]')
    other.keyboard.press("End")
    other.keyboard.press("Enter")
    other.keyboard.type("Sam thanked the pharmacist.")
    wait_saved(other)
    expected.append("Sam thanked the pharmacist.")
    # the first window, one revision behind, is told and shown the latest story
    page.click('input[aria-label="Sentence 1"]')
    page.keyboard.press("End")
    page.keyboard.type("!")
    page.wait_for_selector("#saved:has-text('changed in another window')", timeout=10_000)
    assert lines_of(page) == expected
    assert other.problems == []
    second.close()

    page.click('input[aria-label="Sentence 6"]')
    page.keyboard.press("End")
    page.keyboard.press("Enter")
    page.keyboard.type("Sam went home.")
    page.click("#submit")
    page.wait_for_selector("#completion-code")
    assert page.text_content("#completion-code").strip() == "PHARMACY-DONE"
    assert page.problems == []
    context.close()

    numbered = export(writing_server.port, "txt", kit.TOKEN)
    (story,) = read_numbered(numbered)
    assert story == [(101 + i, s) for i, s in enumerate([*expected, "Sam went home."])]
    path = tmp_path / "stories.txt"
    path.write_text(numbered, encoding="utf-8")
    for corpus in (read_stories(path, format="numbered"), read_stories(path)):
        (read,) = corpus.stories
        assert [(s.id, s.text) for s in read.sentences] == [(str(i), t) for i, t in story]
    path = tmp_path / "stories.jsonl"
    path.write_text(export(writing_server.port, "jsonl", kit.TOKEN), encoding="utf-8")
    (read,) = read_stories(path, format="jsonl").stories
    assert read.id == "1" and [s.text for s in read.sentences] == [t for _, t in story]

    corpus = [s for s in read_stories(CORPUS, format="plain").stories
              if len(s.sentences) <= 20][:MORE_STORIES]
    for number, written in enumerate(corpus):
        person = http_participant(writing_server.port, f"corpus{number:02d}")
        person.start()
        assert person.request("POST", "/consent", form={"choice": "agree"})[0] == 303
        assert person.request("POST", "/begin", form={})[0] == 303
        status, data = person.request("POST", "/api/story/submit",
                                      {"lines": [s.text for s in written.sentences]})
        assert status == 200, data
        person.connection.close()
    path = tmp_path / "all.txt"
    path.write_text(export(writing_server.port, "txt", kit.TOKEN), encoding="utf-8")
    exported = read_numbered(path.read_text(encoding="utf-8"))
    assert [[t for _, t in s] for s in exported[1:]] == [
        [s.text for s in written.sentences] for written in corpus]
    out = tmp_path / "learned"
    run = subprocess.run([sys.executable, "-m", "quixote", "stories", "learn", str(path),
                          "--format", "numbered", "--vectors", "lexical", "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert f"{1 + MORE_STORIES} stories" in run.stdout
    events = json.loads((out / "events.json").read_text())
    learned_ids = [s["id"] for e in events["events"] for s in e["sentences"]] + [
        s["id"] for s in events["discarded"]]
    assert sorted(learned_ids) == sorted(str(i) for s in exported for i, _ in s)
    assert len(events["events"]) >= 5
