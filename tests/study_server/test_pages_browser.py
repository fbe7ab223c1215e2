"""Every page in real Chromium at a desktop's width and a phone's: not one console error, no
page error, no Content-Security-Policy violation, and nothing past the right edge of the
window. One served study with every phase (play, comparisons, writing) and a workbench
project with stories and a trained agent; each width walks a participant from the consent
to the completion code, the error pages, the researcher's pages and the workbench's."""

from __future__ import annotations

import json
import os
import time
import urllib.request
from pathlib import Path

import pytest

from study_server.workbench.learning import pipeline_modules

pytestmark = [pytest.mark.browser, pytest.mark.slow]

DATA = Path(__file__).resolve().parents[2] / "agents" / "data"
FREE_TEXT_READY = all(pipeline_modules()[m] for m in ("reading", "clustering", "drawing"))
"""Free text is read, clustered and its plot graph drawn: the workbench learns the shipped
crowd stories (else the clean corpus, which has no graph to draw)."""
CORPUS = DATA / ("pharmacy_world_stories.txt" if FREE_TEXT_READY else "stories.jsonl")
WIDTHS = (1280, 360)
PAGES = 27
"""The pages the walk opens, pictures opened alone not counted."""
STORY = ["Sam woke up with a fever.", "Sam walked to the clinic.",
         "The doctor gave Sam a prescription.", "Sam went to the bank for money.",
         "Sam bought the medicine at the pharmacy.", "Sam went home and took it."]
WORKBENCH_PAGES = ("stories", "events", "graph", "mapping", "agent", "train", "versions")
OVERFLOW = """() => {
  const width = window.innerWidth;
  const past = [];
  if (document.documentElement.scrollWidth > width) {
    past.push("the document is " + document.documentElement.scrollWidth + " px wide");
  }
  for (const element of document.querySelectorAll("body *")) {
    const right = element.getBoundingClientRect().right;
    if (right > width + 1) {
      const name = element.tagName.toLowerCase() + (element.id ? "#" + element.id : "") +
        (element.className && typeof element.className === "string" ?
         "." + element.className.trim().split(/\\s+/).join(".") : "");
      past.push(name + " ends at " + Math.round(right) + " px: " +
                (element.textContent || "").trim().slice(0, 40));
    }
  }
  return past.slice(0, 8);
}"""
"""What runs past the window's right edge (the first few)."""
VIOLATIONS = """document.addEventListener("securitypolicyviolation", (event) => {
  window.reportViolation(event.violatedDirective + " refused " + (event.blockedURI || "inline") +
                         " at " + event.sourceFile + ":" + event.lineNumber);
});"""
"""Reports every CSP violation to the test (added before any of the page's scripts)."""


def api(base: str, token: str, method: str, path: str, body=None, data=None,
        content_type="application/json") -> dict:
    """A researcher's request with the bearer token; the JSON reply."""
    payload = data if data is not None else (None if body is None else json.dumps(body).encode())
    request = urllib.request.Request(f"{base}{path}", data=payload, method=method, headers={
        "Authorization": f"Bearer {token}", **({"Content-Type": content_type}
                                               if payload is not None else {})})
    with urllib.request.urlopen(request, timeout=240) as response:
        return json.loads(response.read())


def multipart(fields: dict[str, str], file_name: str, file_bytes: bytes) -> tuple[bytes, str]:
    """A multipart form body with one file, and its content type."""
    boundary = "quixote-pages-boundary"
    parts = [f'--{boundary}\r\nContent-Disposition: form-data; name="{name}"\r\n\r\n{value}\r\n'
             .encode() for name, value in fields.items()]
    parts.append(f'--{boundary}\r\nContent-Disposition: form-data; name="file"; '
                 f'filename="{file_name}"\r\nContent-Type: text/plain\r\n\r\n'.encode()
                 + file_bytes + b"\r\n")
    return b"".join(parts) + f"--{boundary}--\r\n".encode(), \
        f"multipart/form-data; boundary={boundary}"


@pytest.fixture(scope="module")
def site(tmp_path_factory, replay_dir, kit):
    """One served study with every phase, and a workbench project whose stories are the
    shipped clean corpus, with one finished training job."""
    folder = tmp_path_factory.mktemp("pages")
    design = kit.write_design(folder, study={"phases": ["play", "comparisons", "writing"]},
                              stimulus={"playback_speed": 40},
                              writing={"min_sentences": 4, "max_sentences": 20})
    server = kit.ServerProcess(folder, replay_dir, folder / "pages.sqlite3", 8, design,
                               ("--sessions-per-address", "0")).start()
    base = f"http://127.0.0.1:{server.port}"
    try:
        project = api(base, kit.TOKEN, "POST", "/researcher/workbench/api/projects",
                      {"name": "pages"})["id"]
        body, kind = multipart({"format": "auto", "base": "1"}, "stories.jsonl",
                               (DATA / "pharmacy_world_stories.txt").read_bytes())
        api(base, kit.TOKEN, "POST", f"/researcher/workbench/api/p/{project}/upload",
            data=body, content_type=kind)
        job = api(base, kit.TOKEN, "POST", f"/researcher/workbench/api/p/{project}/train",
                  {"version": 2, "episodes": 2000, "seed": 0})
        deadline = time.monotonic() + 120
        while job["status"] not in ("done", "failed") and time.monotonic() < deadline:
            time.sleep(0.2)
            job = api(base, kit.TOKEN, "GET", f"/researcher/workbench/api/jobs/{job['id']}")
        assert job["status"] == "done", job
        yield base, project
    finally:
        server.stop()


def until(page, expression: str, seconds: float = 20) -> None:
    """Wait until ``expression`` is true in the page (polled from here: the pages' CSP
    forbids the string evaluation Playwright's wait_for_function uses)."""
    deadline = time.monotonic() + seconds
    while not page.evaluate(expression):
        assert time.monotonic() < deadline, f"never true: {expression}"
        page.wait_for_timeout(100)


class Walk:
    """A browser context at one width that checks every page it is shown."""

    def __init__(self, browser, width: int):
        self.context = browser.new_context(viewport={"width": width, "height": 800})
        self.problems: list[str] = []
        self.pages: list[str] = []
        self.refused: set[str] = set()
        """Addresses expected to answer 4xx (Chromium logs that as a console error)."""
        self.context.expose_function("reportViolation",
                                     lambda text: self.problems.append(f"CSP: {text}"))
        self.context.add_init_script(VIOLATIONS)
        self.page = self.new_tab()

    def new_tab(self):
        page = self.context.new_page()
        page.on("pageerror", lambda error: self.problems.append(f"page error: {error}"))
        page.on("console", lambda message: self.console(page, message))
        return page

    def console(self, page, message) -> None:
        if message.type != "error":
            return
        url = message.location["url"]
        if (message.text.startswith("Failed to load resource: the server responded with a "
                                    "status of 4") and url in self.refused):
            return  # the refusal itself
        self.problems.append(f"console on {page.url}: {message.text} ({url})")

    def refusal(self, name: str, url: str, page) -> None:
        """Open an address the server refuses (a 4xx page) and check it."""
        self.refused.add(url)
        response = page.goto(url)
        assert 400 <= response.status < 500, (url, response.status)
        self.check(name, page)

    def check(self, name: str, page=None, fits: bool = True) -> None:
        """The page as it is now: nothing past the right edge unless not ``fits`` (a
        picture opened alone); its console and CSP problems are collected as they happen."""
        page = page or self.page
        page.wait_for_load_state("load")
        self.pages.append(name)
        if os.environ.get("QUIXOTE_SCREENSHOTS"):
            folder = Path(os.environ["QUIXOTE_SCREENSHOTS"])
            folder.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(folder / f"page-{page.viewport_size['width']}-"
                                     f"{name.replace(' ', '-').replace('/', '')}.png"),
                            full_page=True)
        for past in page.evaluate(OVERFLOW) if fits else ():
            self.problems.append(f"{name} at {page.viewport_size['width']} px: {past}")


def participant(walk: Walk, base: str) -> None:
    """Consent, instructions, a play given up, three comparisons with both replays watched,
    a story written, the completion code."""
    page = walk.page
    page.goto(f"{base}/?PROLIFIC_PID=pages{page.viewport_size['width']}&STUDY_ID=s&SESSION_ID=t")
    walk.check("consent")
    page.click("text=I agree to take part")
    page.wait_for_selector("text=Instructions")
    walk.check("instructions")
    page.click('form[action="/begin"] button')
    page.wait_for_selector('#main[data-ready="true"][data-phase="play"]')
    walk.check("play")
    page.click("#give-up")
    page.wait_for_selector("#play-done:not([hidden])")
    walk.check("play, given up")
    page.click("#continue")
    for number in (1, 2, 3):
        page.wait_for_selector(f"text=Comparison {number} of 3")
        page.wait_for_selector('#main[data-ready="true"]')
        page.click('button.play[data-replay="1"]')
        page.click('button.play[data-replay="2"]')
        for replay in (1, 2):
            page.wait_for_selector(f'#stage-{replay}[data-state="ended"]', timeout=20_000)
        page.wait_for_selector("#answer:not([disabled])")
        walk.check(f"comparison {number}, both replays watched")
        page.click('button[data-answer="both"]')
    page.wait_for_selector('#main[data-ready="true"][data-phase="writing"]')
    page.click('input[aria-label="Sentence 1"]')
    for index, sentence in enumerate(STORY):
        if index:
            page.keyboard.press("Enter")
        page.keyboard.type(sentence)
    page.wait_for_selector("#submit:not([disabled])")
    walk.check("writing")
    page.click("#submit")
    page.wait_for_selector("#completion-code")
    walk.check("done")


def error_pages(walk: Walk, base: str) -> None:
    """Declining, leaving early, another attempt of a Prolific ID, unknown and forbidden
    addresses."""
    page = walk.new_tab()
    width = page.viewport_size["width"]
    page.goto(f"{base}/?PROLIFIC_PID=decliner{width}")
    page.click("text=I do not agree")
    page.wait_for_selector("text=You chose not to take part")
    walk.check("declined", page)
    page.context.clear_cookies()
    page.goto(f"{base}/?PROLIFIC_PID=leaver{width}")
    page.click("text=I agree to take part")
    page.click("#leave")
    page.wait_for_selector("#completion-code")
    walk.check("left early", page)
    page.context.clear_cookies()
    # the walker's id from another browser, without the attempt's ids: an attempt of its own
    page.goto(f"{base}/?PROLIFIC_PID=pages{width}")
    page.wait_for_selector("text=I agree to take part")
    walk.check("another attempt", page)
    page.context.clear_cookies()
    for path in ("/no-such-page", "/researcher/"):
        walk.refusal(f"error at {path}", f"{base}{path}", page)
    page.close()


def researcher(walk: Walk, base: str, token: str, project: int) -> None:
    """Login, the overview, the stories, the live report, a preview; the workbench."""
    page = walk.page
    page.goto(f"{base}/researcher/login")
    walk.check("login")
    page.fill("#token", token)
    page.click('button:has-text("Log in")')
    page.wait_for_selector("#table1")
    walk.check("overview")
    page.goto(f"{base}/researcher/stories")
    walk.check("stories")
    page.goto(f"{base}/researcher/analysis/")
    page.wait_for_selector("#verdicts li")
    until(page, "[...document.images].every(i => i.complete)")
    pictures = page.evaluate("[...document.images].map(i => i.src)")
    assert pictures
    walk.check("live report")
    page.goto(f"{base}/researcher/workbench/")
    walk.check("workbench")
    for name in WORKBENCH_PAGES:
        page.goto(f"{base}/researcher/workbench/p/{project}/{name}")
        if name == "agent":
            page.wait_for_selector('section[data-condition="C3"] .player svg')
        if name == "graph" and FREE_TEXT_READY:
            until(page, "document.getElementById('graph').complete")
        walk.check(f"workbench {name}")
    if FREE_TEXT_READY:
        pictures.append(f"{base}/researcher/workbench/p/{project}/graph.svg")
    walk.pictures = len(pictures)  # the live report shows the figures its answers allow
    for url in pictures:  # opened alone, as a document of its own
        page.goto(url)
        walk.check(url.rsplit("/", 1)[-1], fits=False)
    page.goto(f"{base}/researcher/")
    page.click("text=Walk the study (preview)")
    page.wait_for_selector(".banner")
    walk.check("preview")


@pytest.mark.parametrize("width", WIDTHS)
def test_every_page_is_clean_and_fits_the_window(browser, site, kit, width):
    base, project = site
    walk = Walk(browser, width)
    try:
        participant(walk, base)
        error_pages(walk, base)
        researcher(walk, base, kit.TOKEN, project)
    finally:
        walk.context.close()
    # every page once, and each picture: the live report draws the figures its few answers
    # allow (which comparisons the walker was given, the ranking only where its intervals
    # can be estimated), and the plot graph
    assert len(walk.pages) == PAGES + walk.pictures, walk.pages
    assert walk.pictures >= 1 + FREE_TEXT_READY
    assert ("graph.svg" in walk.pages) == FREE_TEXT_READY
    assert walk.problems == [], "\n".join(walk.problems)
