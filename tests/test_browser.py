"""The viewer in a real browser: Debian's chromium driven by playwright (nothing downloaded),
on a scenario served live with ``--viewer``. Screenshots go to a temporary folder (named in the output). Skipped, with
the reason, only where chromium or playwright cannot be had (the bootstrap installs both)."""

import shutil
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from .conftest import ROOT

sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (make test installs it)")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [
    pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed (make test installs it)"),
    pytest.mark.slow,
]
STOP_DURING_PICK = """name: stop during the pick, watched
seed: 5
operator: {hand: right, pointing: exact}
script:
- {at: 8.0, say: pick}
- {at: 8.5, point: bb1, for: 2.0}
- {at: 11.0, say: 'stop, stop!'}
until: 13.0
expect:
- {said: "Stop received. Task aborted."}
"""  # the pick late enough for the browser to be on the page before it
STOP_GUARD = "Cell/Priorities/Stop guard"
FLOWS = "Cell/Priorities/Task flows/Which task"  # the flows of the tasks
RACE = "Race for object"


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    """Where the screenshots go (a temporary folder: its path is in the test's output)."""
    folder = tmp_path_factory.mktemp("screenshots")
    print(f"screenshots: {folder}")
    return folder


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """A stop during a pick, in real time with a viewer, and a browser on its page."""
    port = _free_port()
    scenario = tmp_path_factory.mktemp("browser") / "stop_during_pick.yaml"
    scenario.write_text(STOP_DURING_PICK)
    cmd = [sys.executable, "-m", "app", "scenario", str(scenario), "--speed", "realtime",
           "--viewer", f"127.0.0.1:{port}", "--linger", "60"]  # fmt: skip
    child = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        tab = browser.new_page(viewport={"width": 1600, "height": 1000})
        deadline = time.monotonic() + 30
        while True:
            try:
                tab.goto(f"http://127.0.0.1:{port}/")
                break
            except sync_api.Error:
                assert time.monotonic() < deadline, "the viewer did not come up"
                time.sleep(0.3)
        tab.wait_for_selector(f'[data-path="{STOP_GUARD}"]', timeout=30_000)
        yield tab
        browser.close()
    child.terminate()
    child.wait(timeout=30)


def _status(tab, path_end):
    return tab.eval_on_selector(f'[data-path$="{path_end}"]', "e => e.dataset.status")


def test_the_race_and_the_stop_guard_change_colour_as_the_scenario_runs(page, shots):
    t = float(page.inner_text("#clock").split()[2])
    assert t < 7.5, f"the browser reached the page at t = {t} s, after the pick began"
    race, colours = set(), set()
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not page.evaluate("document.querySelector('#live').textContent == 'ended'"):
        race.add(_status(page, RACE))
        colours.add(page.eval_on_selector(f'[data-path$="{RACE}"] .st', "e => getComputedStyle(e).backgroundColor"))
        time.sleep(0.05)
    page.screenshot(path=str(shots / "viewer-live-end.png"))
    assert "RUNNING" in race and len(race) >= 2, race  # seen live: asked, then answered (or cancelled)
    assert len(colours) >= 2, colours
    # the stop guard succeeds for the one tick the stop is heard: step through the timeline to it
    page.click("#play")  # pause
    ticks = int(page.get_attribute("#scrub", "max")) + 1
    guard = {}
    for i in range(ticks):
        page.eval_on_selector("#scrub", f"(e) => {{ e.value = {i}; e.dispatchEvent(new Event('input')); }}")
        guard[i] = _status(page, STOP_GUARD)
    stopped = [i for i, s in guard.items() if s == "SUCCESS"]
    assert stopped and set(guard.values()) >= {"SUCCESS", "FAILURE"}, guard
    page.eval_on_selector("#scrub", f"(e) => {{ e.value = {stopped[0]}; e.dispatchEvent(new Event('input')); }}")
    colour = page.eval_on_selector(f'[data-path="{STOP_GUARD}"] .st', "e => getComputedStyle(e).backgroundColor")
    assert colour == "rgb(200, 230, 201)"  # the legend's green for success
    assert 'says "Stop received. Task aborted."' in page.inner_text("#events")  # in words, as the demo prints it
    page.screenshot(path=str(shots / "viewer-stop-heard.png"))


def test_the_map_shows_the_selected_target_and_the_step_buttons_move_one_tick(page, shots):
    page.click("#play") if page.inner_text("#play") == "pause" else None
    ticks = int(page.get_attribute("#scrub", "max")) + 1
    selected_at = None
    for i in range(ticks):
        page.eval_on_selector("#scrub", f"(e) => {{ e.value = {i}; e.dispatchEvent(new Event('input')); }}")
        if page.query_selector('#map .selected[data-id="bb1"]') is not None:
            selected_at = i
            break
    assert selected_at is not None, "bb1 was selected at some tick and drawn on the map"
    assert page.query_selector('#map .detection[data-id="bb1"]') is not None
    tick = int(page.evaluate("document.body.dataset.tick"))
    page.click("#step")
    assert int(page.evaluate("document.body.dataset.tick")) == tick + 1
    page.click("#back")
    assert int(page.evaluate("document.body.dataset.tick")) == tick
    page.screenshot(path=str(shots / "viewer-selected.png"))


def test_the_map_draws_the_arm_from_above_and_its_hand_moves_to_the_pick(page, shots):
    page.click("#play") if page.inner_text("#play") == "pause" else None
    ticks = int(page.get_attribute("#scrub", "max")) + 1

    def at(i):
        page.eval_on_selector("#scrub", f"(e) => {{ e.value = {i}; e.dispatchEvent(new Event('input')); }}")
        hand = page.query_selector("#map .hand")
        assert hand is not None and page.query_selector("#map .arm") is not None, f"tick {i}: no arm drawn"
        grip = page.eval_on_selector("#map .gripper", "e => e.textContent")
        return float(hand.get_attribute("cx")), float(hand.get_attribute("cy")), grip

    first, last = at(0), at(ticks - 1)
    assert first[2].startswith("gripper open"), first
    assert np.hypot(first[0] - last[0], first[1] - last[1]) > 0.05, (first, last)  # it reached for bb1, then stopped
    page.screenshot(path=str(shots / "viewer-arm.png"))


def _at_tick(page, i):
    page.eval_on_selector("#scrub", f"(e) => {{ e.value = {i}; e.dispatchEvent(new Event('input')); }}")


def _pause(page):
    if page.inner_text("#play") == "pause":
        page.click("#play")


def test_follow_mode_unfolds_the_path_to_what_runs_and_folds_the_rest(page, shots):
    """The default: while the pick runs, the pick flow is open down to the robot's skill and
    the other flows are one line each, so the running node is on the first screen."""
    _pause(page)
    assert page.is_checked("#follow")
    ticks = int(page.get_attribute("#scrub", "max")) + 1
    picking = None
    for i in range(ticks):
        _at_tick(page, i)
        if _status(page, "Pick flow/pick or explain/Pick/Pick as heard/Pick object/Robot pick") == "RUNNING":
            picking = i
            break
    assert picking is not None, "the pick ran at some tick"
    robot_pick = page.locator('[data-path$="Pick object/Robot pick"]')
    assert robot_pick.is_visible()
    assert robot_pick.bounding_box()["y"] < 1000  # on the first screen of a 1600x1000 window
    assert not page.locator(f'[data-path="{FLOWS}/Place flow/Place?"]').is_visible()  # folded: one line
    assert page.locator(f'[data-path="{FLOWS}/Place flow"]').is_visible()
    height = page.evaluate("document.querySelector('#tree').scrollHeight")
    page.screenshot(path=str(shots / "viewer-follow.png"))
    page.uncheck("#follow")  # everything unfolded: the whole tree, as before
    full = page.evaluate("document.querySelector('#tree').scrollHeight")
    assert full > 2 * height, (height, full)
    page.check("#follow")


def test_a_false_guard_is_drawn_neutral_and_a_failed_skill_red(page, shots):
    _pause(page)
    _at_tick(page, 0)  # nothing commanded yet: the task flows' guard is false, no flow is ticked
    guard = '[data-path="Cell/Priorities/Task flows/Task?"]'
    assert page.eval_on_selector(guard, "e => [e.dataset.status, e.dataset.outcome]") == ["FAILURE", "false"]
    grey = page.eval_on_selector(f"{guard} .st", "e => getComputedStyle(e).backgroundColor")
    assert grey == "rgb(224, 224, 224)" and page.inner_text(f"{guard} .st") == "false"
    flows = '[data-path="Cell/Priorities/Task flows"]'  # failed because its guard said no: neutral too
    assert page.eval_on_selector(flows, "e => e.dataset.outcome") == "false"
    assert page.locator(f'[data-path="{FLOWS}/Pick flow"]').is_visible()  # each flow a line, not ticked
    assert page.eval_on_selector(f'[data-path="{FLOWS}/Pick flow"]', "e => e.dataset.status") == "INVALID"
    red = page.eval_on_selector("#legend .st.FAILURE", "e => getComputedStyle(e).backgroundColor")
    assert red == "rgb(255, 205, 210)" and red != grey
    page.screenshot(path=str(shots / "viewer-false-guards.png"))


def test_the_search_box_finds_a_node_and_unfolds_its_parents(page, shots):
    _pause(page)
    _at_tick(page, 0)
    target = page.locator(
        '[data-path$="Place flow/place or explain/Place/Place as heard/Place object/Prompt for area"]'
    )
    assert not target.is_visible()  # folded away in follow mode
    page.fill("#search", "Prompt for area")
    assert target.is_visible() and "match" in target.get_attribute("class")
    assert page.inner_text("#search-count").endswith("found")
    page.screenshot(path=str(shots / "viewer-search.png"))
    page.fill("#search", "")


def test_the_perception_rates_are_over_the_last_seconds(page):
    _pause(page)
    ticks = int(page.get_attribute("#scrub", "max")) + 1
    rates = set()
    for i in range(0, ticks, 10):
        _at_tick(page, i)
        rates.add(page.inner_text("#rate"))
    assert any("frames/s" in r and "over the last" in r for r in rates), rates
    assert not any(r.startswith("0.0 frames/s") for r in rates), rates


def test_the_map_reads_labels_apart_people_where_they_stand_their_rays_and_the_cameras_side(page, shots):
    """Found at 100 %: two bolts 4 cm apart ran their class labels together, and the people
    and the camera were not on the map."""
    page.wait_for_function("session !== null && session.ended", timeout=60_000)
    _pause(page)
    ticks = int(page.get_attribute("#scrub", "max")) + 1
    pointing = None
    for i in range(ticks):
        _at_tick(page, i)
        if page.query_selector("#map .ray") is not None:
            pointing = i
            break
    assert pointing is not None, "a tick where the operator points"
    boxes = page.eval_on_selector_all("#map text.label", "es => es.map(e => { const b = e.getBBox(); "
                                      "return [e.textContent, b.x, b.y, b.width, b.height]; })")  # fmt: skip
    assert len(boxes) >= 9  # every detection, the operator, the gripper
    for i, (ta, xa, ya, wa, ha) in enumerate(boxes):
        for tb, xb, yb, wb, hb in boxes[i + 1 :]:
            apart = xa + wa <= xb or xb + wb <= xa or ya + ha <= yb or yb + hb <= ya
            assert apart, (ta, tb)
    assert any(t.startswith("bb1 big bolt") for t, *_ in boxes)
    operator = page.query_selector('#map .person[data-operator="true"]')
    assert operator is not None and "operator (person 0)" in page.eval_on_selector("#map", "e => e.textContent")
    assert page.query_selector('#map .ray[data-person="0"]') is not None
    assert "camera's side" in page.eval_on_selector("#map", "e => e.textContent")
    size = page.eval_on_selector("#map text.label", "e => e.getBoundingClientRect().height")
    assert size >= 10  # px on the page: readable at 100 %
    page.locator("#map").screenshot(path=str(shots / "viewer-map.png"))


def test_a_composite_folds_and_unfolds_its_subtree(page):
    flow = page.locator(f'[data-path="{FLOWS}/Pick flow"]')
    child = page.locator(f'[data-path="{FLOWS}/Pick flow/Pick?"]')
    before = child.is_visible()
    flow.click()
    assert child.is_visible() != before
    flow.click()
    assert child.is_visible() == before


def test_a_headless_screenshot_with_a_virtual_time_budget_ends(tmp_path):
    """Reported: ``chromium --headless --virtual-time-budget=5000 --screenshot`` of a live
    viewer hung until its 60 s timeout. Not reproduced (a live scenario, an ended one, a
    camera run); this keeps it so: the screenshot is written and chromium ends by itself."""
    port = _free_port()
    cmd = [sys.executable, "-m", "app", "scenario", str(ROOT / "tests" / "scenarios" / "t1_sort_left.yaml"),
           "--speed", "realtime", "--viewer", f"127.0.0.1:{port}", "--linger", "5"]  # fmt: skip
    child = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while True:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            assert time.monotonic() < deadline, "the viewer did not come up"
            time.sleep(0.2)
        shot = tmp_path / "shot.png"
        done = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=5000",
                               "--window-size=1600,1000", f"--screenshot={shot}", f"http://127.0.0.1:{port}/"],
                              capture_output=True, text=True, timeout=120)  # fmt: skip
        assert done.returncode == 0 and shot.stat().st_size > 10_000, done.stderr[-500:]
    finally:
        child.terminate()
        child.wait(timeout=30)
