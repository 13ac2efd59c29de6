"""`kiwi ui` in a real browser (Playwright on Debian's chromium): draw, Go, detours, emergency stop, heartbeat, roles."""
from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from ui_fixtures import launch_chromium, serve, sync_playwright

ROOT = Path(__file__).resolve().parents[1]
STOP_WITHIN_S = 0.25  # the bound: motors at neutral within 250 ms of the click


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as p:
        browser = launch_chromium(p)
        yield browser
        browser.close()


@pytest.fixture
def ui():
    server, host, hub = serve()
    yield server, host, hub
    host.stop("test over")
    host.wait(10)
    server.stop()


def open_page(browser, url):
    page = browser.new_page(viewport={"width": 1280, "height": 760})
    page.goto(url)
    page.wait_for_function("window.kiwi && window.kiwi.world && window.kiwi.role !== 'connecting'")
    return page


def draw(page, world_points, steps: int = 12):
    """A mouse stroke through world points (metres), as a hand would drag it."""
    box = page.locator("#canvas").bounding_box()
    pixels = [page.evaluate("([x, y]) => window.kiwi.toPx(x, y)", list(p)) for p in world_points]
    page.mouse.move(box["x"] + pixels[0][0], box["y"] + pixels[0][1])
    page.mouse.down()
    for px, py in pixels[1:]:
        page.mouse.move(box["x"] + px, box["y"] + py, steps=steps)
    page.mouse.up()


def draw_the_track(page):
    """The paper's Fig. 8 track: from the robot at (0, 0) straight through both obstacles to (4, 0)."""
    draw(page, [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (4.0, 0.0)], steps=25)
    page.wait_for_function("window.kiwi.checked !== null || document.getElementById('reason').textContent !== ''")
    assert page.locator("#reason").text_content() == ""


def go(page, speed: str = "0.5"):
    page.fill("#speed", speed)
    page.click("#go")
    page.wait_for_function("window.kiwi.frame !== null && window.kiwi.state === 'running'")


def wait_idle(host, timeout_s: float = 60.0):
    assert host.wait(timeout_s), "the run did not end"
    assert host.state == "idle"


def test_a_drawn_stroke_runs_round_both_obstacles_and_the_page_shows_it(browser, ui):
    server, host, _hub = ui
    page = open_page(browser, server.url)
    draw_the_track(page)
    go(page)
    # A detour under way while a sonar shows a range: the table's text at that very moment.
    sonar_text = page.wait_for_function(
        """() => { const f = window.kiwi.frame;
                  const shown = !document.getElementById('suspended').hidden;
                  return f && f.mode === 'detour' && shown && f.sonar.some((s) => s.range_m !== null)
                         && document.querySelector('#sonar tbody').innerText; }""", timeout=30_000).json_value()
    page.screenshot(path=str(ROOT / "docs" / "ui.png"))
    assert re.search(r"\d\.\d\d m", sonar_text), sonar_text  # a range shown as a number in metres
    started, frames0 = time.monotonic(), page.evaluate("window.kiwi.seen.framesReceived")
    time.sleep(2.0)
    fps = (page.evaluate("window.kiwi.seen.framesReceived") - frames0) / (time.monotonic() - started)
    wait_idle(host)
    outcome = host.outcome
    assert outcome.emulator.collisions == 0
    assert outcome.record.stopped_by == "done"
    kinds = [e.kind for e in outcome.planner.events]
    assert kinds.count("rejoined") >= 2 and "detour" in kinds
    truth_end = outcome.emulator.plant.pose[:2]
    assert abs(truth_end[0] - 4.0) < 0.1 and abs(truth_end[1]) < 0.1  # arrived at the track's end
    page.wait_for_selector("#events li[data-kind=ended]")
    assert page.locator("#events li[data-kind=detour]").count() >= 1
    assert page.locator("#events li[data-kind=rejoined]").count() >= 2
    assert page.evaluate("window.kiwi.seen.detourShown")
    assert fps >= 20, f"the page received {fps:.1f} frames/s"
    assert "collisions" in page.locator("#summary").inner_text()
    page.close()


@pytest.mark.parametrize("how", ["button", "space bar"])
def test_the_emergency_stop_puts_the_motors_at_neutral_within_250_ms(browser, ui, how):
    server, host, _hub = ui
    page = open_page(browser, server.url)
    draw_the_track(page)
    go(page)
    page.wait_for_function("window.kiwi.frame.t_s > 2.0")
    clicked = time.monotonic()
    if how == "button":
        page.click("#estop")
    else:
        page.keyboard.press("Space")
    wait_idle(host, 10)
    neutral = host.motor_record.neutral_since(clicked)
    assert neutral is not None, "the motors were not left at neutral"
    assert neutral - clicked <= STOP_WITHIN_S, f"neutral {1e3 * (neutral - clicked):.0f} ms after the click"
    assert host.motor_record.emulated_delay_s(clicked) <= STOP_WITHIN_S  # on the emulator's clock too
    assert host.summary["stopped_by"] == "emergency stop pressed on the page"
    assert host.outcome.record.rows[-1]["t_s"] < 6.0  # it stopped there, it did not finish
    page.close()


def test_closing_the_page_mid_run_stops_the_motors_within_250_ms(browser, ui):
    server, host, _hub = ui
    page = open_page(browser, server.url)
    draw_the_track(page)
    go(page)
    page.wait_for_function("window.kiwi.frame.t_s > 2.0")
    closed = time.monotonic()
    page.close()
    wait_idle(host, 10)
    neutral = host.motor_record.neutral_since(closed)
    assert neutral is not None and neutral - closed <= STOP_WITHIN_S, \
        f"neutral {None if neutral is None else round(1e3 * (neutral - closed))} ms after the page closed"
    assert host.motor_record.emulated_delay_s(closed) <= STOP_WITHIN_S
    assert host.summary["stopped_by"] in ("the driving page closed",
                                          "the driving page went silent (no heartbeat for 0.3 s)")


def test_a_refused_stroke_shows_its_reason(browser, ui):
    server, host, _hub = ui
    page = open_page(browser, server.url)
    draw(page, [(0.0, 0.0), (0.01, 0.0)], steps=3)  # a dab, not a track
    page.wait_for_function("document.getElementById('reason').textContent !== ''")
    reason = page.locator("#reason").text_content()
    assert reason.startswith("stroke: the stroke is only") and "cm long" in reason
    assert page.locator("#go").is_disabled()
    assert host.run_id == 0
    page.close()


def test_a_second_page_watches_and_cannot_drive(browser, ui):
    server, host, _hub = ui
    driver = open_page(browser, server.url)
    watcher = open_page(browser, server.url)
    assert driver.evaluate("window.kiwi.role") == "driver"
    assert watcher.evaluate("window.kiwi.role") == "watcher"
    draw(watcher, [(0.0, 0.0), (2.0, 0.0)])  # the watcher's canvas does not take strokes
    assert watcher.evaluate("window.kiwi.stroke.length") == 0
    draw_the_track(driver)
    watcher.wait_for_function("window.kiwi.track !== null")  # it sees the driver's track
    assert watcher.locator("#go").is_disabled()
    watcher.evaluate("window.kiwi.send({type: 'go', speed_m_s: 0.5})")  # forced past the disabled button
    watcher.wait_for_function("document.getElementById('reason').textContent.includes('watches')")
    time.sleep(0.3)
    assert host.run_id == 0 and host.state == "idle"
    go(driver)
    watcher.wait_for_function("window.kiwi.frame !== null")  # it watches the run live
    driver.click("#stop")
    wait_idle(host, 10)
    assert host.summary["stopped_by"] == "stop pressed on the page"
    driver.close()
    watcher.close()


def test_by_hand_the_arrow_keys_drive_and_letting_go_stops(browser, ui):
    server, host, _hub = ui
    page = open_page(browser, server.url)
    page.fill("#speed", "0.2")
    page.click("#hand")
    page.wait_for_function("window.kiwi.frame !== null && window.kiwi.frame.kind === 'hand'")
    page.wait_for_function("window.kiwi.seen.sonarShown > 0")  # the ranges at rest, live
    page.locator("body").click(position={"x": 5, "y": 700})  # focus off the speed field
    page.keyboard.down("ArrowUp")
    time.sleep(1.5)
    page.keyboard.up("ArrowUp")
    moved = host.frame["truth"]
    time.sleep(1.0)
    rest = host.frame["truth"]
    time.sleep(0.5)
    assert moved[0] > 0.15 and abs(moved[1]) < 0.05  # forwards, along the robot's heading
    assert abs(host.frame["truth"][0] - rest[0]) < 0.005  # let go: it stands
    page.click("#stop")
    wait_idle(host, 10)
    assert host.summary["kind"] == "hand" and host.summary["collisions"] == 0
    page.close()


def test_with_a_token_the_printed_url_opens_the_page_and_its_socket(browser):
    token = "a-token-of-twenty-chars"
    server, host, _hub = serve(token=token)
    try:
        page = browser.new_page()
        assert page.goto(server.url).status == 401
        page.goto(server.url + f"?token={token}")  # as `kiwi ui --token` prints it
        page.wait_for_function("window.kiwi && window.kiwi.role === 'driver'")  # the socket got in by the cookie
        assert page.evaluate("document.cookie") == ""  # HTTP-only: no script reads the token
        page.close()
    finally:
        server.stop()
