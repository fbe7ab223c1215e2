"""A participant in a real browser (Debian's chromium through Playwright): consent, three
comparisons watching both replays, a reload in the middle, the completion code; then the
database holds three answers mapped to the right agents."""

from __future__ import annotations

import sqlite3

import pytest

from study_server.phases.comparisons.steps import unblind

pytestmark = pytest.mark.browser


@pytest.fixture
def fast_server(tmp_path, server_process, kit):
    """The default study at 40 steps per second, so a replay plays in about a second."""
    design = kit.write_design(tmp_path, stimulus={"playback_speed": 40})
    return server_process(tmp_path / "browser.sqlite3", design=design)


def open_page(browser, viewport):
    context = browser.new_context(viewport=viewport)
    page = context.new_page()
    page.problems = []
    page.on("pageerror", lambda error: page.problems.append(f"page error: {error}"))
    page.on("console", lambda message: message.type == "error"
            and page.problems.append(f"console: {message.text}"))
    return context, page


def tab_to(page, selector: str) -> None:
    """Press Tab until ``selector`` has the focus (keyboard only)."""
    for _ in range(40):
        if page.evaluate(f"document.activeElement === document.querySelector('{selector}')"):
            return
        page.keyboard.press("Tab")
    raise AssertionError(f"Tab never reached {selector}")


def watch_both(page, keyboard: bool = False) -> None:
    page.wait_for_selector('#main[data-ready="true"]')
    for replay in (1, 2):
        play = f'button.play[data-replay="{replay}"]'
        if page.is_disabled(play):  # already watched before a reload
            continue
        if keyboard:
            tab_to(page, play)
            page.keyboard.press("Enter")
        else:
            page.click(play)
        page.wait_for_selector(f'#stage-{replay}[data-state="ended"]', timeout=20_000)
    page.wait_for_selector("#answer:not([disabled])", timeout=10_000)


def test_a_participant_completes_the_study_in_chromium(browser, fast_server):
    base = f"http://127.0.0.1:{fast_server.port}"
    context, page = open_page(browser, {"width": 1100, "height": 900})
    page.goto(f"{base}/?PROLIFIC_PID=browser01&STUDY_ID=s&SESSION_ID=t")
    assert page.url == f"{base}/study"
    tab_to(page, 'button[value="agree"]')  # the agree button has the focus, or Tab finds it
    page.keyboard.press("Enter")
    page.wait_for_selector("text=Start the first comparison")
    page.click("text=Start the first comparison")
    clicked = {}
    token = page.get_attribute("#main", "data-token")
    watch_both(page)
    page.click('button[data-answer="first"]')
    clicked[token] = "first"
    page.wait_for_selector("text=Comparison 2 of 3")
    token = page.get_attribute("#main", "data-token")
    assert token not in clicked
    page.wait_for_selector('#main[data-ready="true"]')
    page.click('button.play[data-replay="1"]')
    page.wait_for_selector('#stage-1[data-state="ended"]', timeout=20_000)
    page.wait_for_function("document.getElementById('status-1').textContent.includes('end')")
    page.reload()  # mid-way: the same comparison, the first replay still counted as ended
    assert page.get_attribute("#main", "data-token") == token
    page.wait_for_selector('#main[data-ready="true"]')
    page.wait_for_function("document.getElementById('status-1').textContent.includes('end')")
    assert page.get_attribute("#answer", "disabled") is not None  # the second is unwatched
    assert page.is_disabled('button[data-answer="first"]')
    watch_both(page)
    page.click('button[data-answer="both"]')
    clicked[token] = "both"
    page.wait_for_selector("text=Comparison 3 of 3")
    token = page.get_attribute("#main", "data-token")
    watch_both(page, keyboard=True)
    tab_to(page, 'button[data-answer="second"]')
    page.keyboard.press("Enter")
    clicked[token] = "second"
    page.wait_for_selector("#completion-code")
    assert page.text_content("#completion-code").strip() == "PHARMACY-DONE"
    assert page.problems == []
    context.close()
    with sqlite3.connect(fast_server.database) as connection:
        rows = connection.execute(
            "SELECT c.token, c.condition, c.other_agent, c.quixote_position, a.answer, "
            "a.choice, c.first_watch_seconds, c.second_watch_seconds FROM answers a "
            "JOIN comparisons c ON c.token = a.comparison_token").fetchall()
    assert len(rows) == 3
    assert sorted(row[1] for row in rows) == ["C1", "C2", "C3"]
    for token, _condition, other, position, answer, choice, first, second in rows:
        assert other in ("baseline", "human")
        assert answer == clicked[token]
        assert choice == unblind(answer, position)
        assert 0.3 < first < 20 and 0.3 < second < 20  # about steps / 40 seconds


def test_a_phone_sized_screen_needs_no_sideways_scrolling(browser, fast_server):
    context, page = open_page(browser, {"width": 360, "height": 740})
    page.goto(f"http://127.0.0.1:{fast_server.port}/")
    page.click("text=I agree to take part")
    page.click("text=Start the first comparison")
    page.wait_for_selector('#stage-1 svg')
    overflow = page.evaluate("document.documentElement.scrollWidth - window.innerWidth")
    assert overflow <= 0
    box = page.locator('button[data-answer="both"]').bounding_box()
    assert box["width"] <= 360 and box["height"] >= 40  # a thumb-sized target
    assert page.text_content("#stage-1 .replay-step").startswith("Step 0 of ")  # the default
    assert page.problems == []
    context.close()


def test_the_step_counter_can_be_hidden_by_the_design(browser, tmp_path, server_process, kit):
    design = kit.write_design(tmp_path, stimulus={"playback_speed": 40, "step_counter": False})
    server = server_process(tmp_path / "hidden.sqlite3", design=design)
    context, page = open_page(browser, {"width": 1100, "height": 900})
    page.goto(f"http://127.0.0.1:{server.port}/")
    page.click("text=I agree to take part")
    page.click("text=Start the first comparison")
    page.wait_for_selector('#main[data-ready="true"]')
    page.click('button.play[data-replay="1"]')
    page.wait_for_selector('#stage-1[data-state="ended"]', timeout=20_000)
    steps = int(page.get_attribute("#stage-1", "data-step"))
    assert steps > 3  # it played, and ...
    for replay in (1, 2):  # ... no counter ever said how long it is
        assert page.text_content(f"#stage-{replay} .replay-step") == ""
    assert page.problems == []
    context.close()
