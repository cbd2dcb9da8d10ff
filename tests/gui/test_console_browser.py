"""The operator console driven like a user, in headless Chromium: feed, level, behaviours, E-stop, hotkeys, session."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from console_support import wait_until, MovingSquareSource, ScriptedPipeline, free_port, screenshot

pytestmark = [pytest.mark.browser, pytest.mark.timeout(120)]


def _wait(predicate, timeout_s: float = 20.0, what: str = "condition"):
    return wait_until(predicate, timeout_s, what, poll_s=0.15)


@pytest.fixture(scope="module")
def console(tmp_path_factory):
    from woz_console.app import AppConfig, ConsoleApp
    sessions = tmp_path_factory.mktemp("sessions")
    # 15 fps keeps the browser suite light on a shared 2-core machine (scripts/bench_parts/console.py
    # measures the full rate).
    app = ConsoleApp(AppConfig(port=free_port(), sessions_dir=sessions, speak=False, gui_fps=15.0),
                     source=MovingSquareSource(fps=15.0), pipeline=ScriptedPipeline())
    app.start()
    if app.runner is None:
        app.stop()
        pytest.skip(f"stage runner unavailable: {app.robot_note or app.stage_error}")
    yield app
    app.stop()


@pytest.fixture(scope="module")
def operator_page(console, browser):
    page = browser.new_page()
    page.goto(_light(console.url))
    page.get_by_role("button", name="EMERGENCY STOP").wait_for(timeout=45000)
    yield page
    page.close()


def _light(url: str) -> str:
    """Draw the 3D view at half resolution: software WebGL on a shared 2-core CI machine is the
    heaviest thing in the page (viser's own ``fixedDpr`` URL parameter)."""
    return url + ("&" if "?" in url else "?") + "fixedDpr=0.5"


def _shot(page, name: str) -> None:
    screenshot(page, name)


def _kinds(app) -> list[str]:
    return [r.event.kind for r in list(app.events)]


def _first_behaviour(app):
    stage = app.stages[0]
    return stage, stage.behaviours[0]


def test_page_loads_and_feed_updates(console, operator_page):
    page = operator_page
    drawn_js = "() => window.__wozFeedAgent ? window.__wozFeedAgent.drawn : null"
    _wait(lambda: (page.evaluate(drawn_js) or {}).get("depth", 0) >= 1, what="both feeds drawn")
    sizes = page.evaluate("() => Array.from(document.querySelectorAll('canvas[data-woz-feed]'))"
                          ".map(c => [c.dataset.wozFeed, c.width, c.height, c.getBoundingClientRect().width])")
    assert sorted(x[0] for x in sizes) == ["colour", "depth"], sizes
    assert all(w == 640 and h == 480 and shown > 200 for _, w, h, shown in sizes), sizes
    # Count the frames drawn in one second: the feeds are live.
    n0 = page.evaluate(drawn_js)["colour"]
    time.sleep(1.0)
    changes = page.evaluate(drawn_js)["colour"] - n0
    assert changes >= 5, f"only {changes} colour frames drawn in 1 s"
    # What is drawn is the frame: the moving square (skin-coloured) is in the colour canvas.
    skin = page.evaluate("""() => { const c = document.querySelector('canvas[data-woz-feed=colour]');
        const px = c.getContext('2d').getImageData(0, 240, 640, 1).data; let n = 0;
        for (let i = 0; i < px.length; i += 4) if (px[i] > 200 && px[i + 1] > 160 && px[i + 2] > 130) n++;
        return n; }""")
    assert skin >= 40, f"the moving square is not in the drawn colour frame ({skin} px)"
    _wait(lambda: "frame #" in page.get_by_test_id("feed-info").inner_text(), what="frame number shown")
    _wait(lambda: "live" in page.get_by_test_id("status").inner_text(), what="feed status 'live'")


def test_feed_is_flow_controlled_by_the_page(console, operator_page):
    """The page agent acknowledges loaded feed images; the feed line names the analysed frame."""
    page = operator_page
    assert page.get_by_test_id("feed-agent").count() == 1, "the agent element is in the page"
    stats = _wait(lambda: next((s for s in console.gui.feed_stats().values()
                                if s["mode"] == "flow" and s["acked"] >= 5), None),
                  what="the page acknowledging feed images")
    assert stats["in_flight"] <= 2
    assert page.evaluate("() => window.__wozFeedAgent.count") >= 5
    _wait(lambda: "boxes from #" in page.get_by_test_id("analysis-info").inner_text(), what="analysis age shown")


def test_level_and_features_show(console, operator_page):
    page = operator_page
    _wait(lambda: page.get_by_test_id("level").inner_text().strip() == "III", what="level III on the page")
    assert page.get_by_test_id("finer").inner_text().strip() == "8"
    assert "STATIC" in page.get_by_test_id("static-state").inner_text()
    assert "back" in page.get_by_test_id("features").inner_text()
    _wait(lambda: "III" in page.get_by_test_id("static-strip").inner_text(), what="the static-pose strip")


def test_click_behaviour_robot_performs_and_logs(console, operator_page):
    page = operator_page
    console.clear_estop()
    stage, b = _first_behaviour(console)
    page.get_by_role("tab", name=stage.title).click()
    page.get_by_role("button", name=b.label).first.click()
    _wait(lambda: console.runner.snapshot().robot.busy, what="robot busy after the click")
    snap = console.runner.snapshot()
    assert snap.playing is not None and snap.playing.behaviour_id == b.id
    rec = _wait(lambda: next((r for r in console.events if r.event.kind == "behaviour.triggered"
                              and r.event.behaviour_id == b.id), None), what="BehaviourTriggered event")
    assert rec.event.source == "button"
    _wait(lambda: b.label in page.get_by_test_id("playing").inner_text(), what="'Playing' shows the behaviour")
    _shot(page, "console_operator.png")


def test_estop_stops_robot(console, operator_page):
    page = operator_page
    console.clear_estop()
    stage, b = _first_behaviour(console)
    page.get_by_role("button", name=b.label).first.click()
    _wait(lambda: console.runner.snapshot().robot.busy, what="robot busy")
    page.get_by_role("button", name="EMERGENCY STOP").click()
    _wait(lambda: console.runner.snapshot().estop, what="E-stop active")
    snap = console.runner.snapshot()
    assert not snap.robot.busy and snap.playing is None and not snap.queue
    assert "estop" in _kinds(console)
    page.get_by_test_id("estop-banner").wait_for(timeout=5000)
    # While stopped, behaviours are refused (the runner says why; the page shows a notification).
    n = sum(1 for k in _kinds(console) if k == "behaviour.started")
    page.get_by_role("button", name=b.label).first.click()
    time.sleep(0.5)
    assert sum(1 for k in _kinds(console) if k == "behaviour.started") == n
    _shot(page, "console_estop.png")
    page.get_by_role("button", name="Clear E-stop (robot may move again)").click()
    _wait(lambda: not console.runner.snapshot().estop, what="E-stop cleared")


def test_hotkey_triggers_behaviour(console, operator_page):
    page = operator_page
    console.clear_estop()
    hot = next(((s, b) for s in console.stages for b in s.behaviours if b.hotkey), None)
    if hot is None:
        pytest.skip("no stage behaviour has a hotkey")
    _stage, b = hot
    page.evaluate("() => document.activeElement && document.activeElement.blur()")  # not in a text box
    page.keyboard.press(b.hotkey.upper())
    rec = _wait(lambda: next((r for r in console.events if r.event.kind == "behaviour.triggered"
                              and r.event.behaviour_id == b.id and r.event.source == "hotkey"), None),
                what=f"hotkey {b.hotkey} to trigger {b.id}")
    assert rec.actor in ("operator", "system")
    page.keyboard.press("Escape")
    _wait(lambda: console.runner.snapshot().estop, what="Esc = E-stop")
    console.clear_estop()


def test_observer_cannot_trigger(console, operator_page, browser):
    page = browser.new_page()
    try:
        page.goto(_light(console.gui.observer_url("127.0.0.1")))
        page.get_by_test_id("observer-banner").wait_for(timeout=45000)
        page.get_by_test_id("level").wait_for(timeout=5000)
        assert page.get_by_role("button", name="EMERGENCY STOP").count() == 0
        stage, b = _first_behaviour(console)
        assert page.get_by_role("button", name=b.label).count() == 0
        assert page.get_by_role("button", name="Start session (starts recording)").count() == 0
        n = len(console.events)
        page.keyboard.press("Escape")
        if b.hotkey:
            page.keyboard.press(b.hotkey.upper())
        time.sleep(0.5)
        assert not console.runner.snapshot().estop
        assert not any(r.event.kind in ("behaviour.triggered", "estop") for r in list(console.events)[n:])
        _wait(lambda: "1 observer" in operator_page.get_by_test_id("status").inner_text(), what="client count")
        # The observer's page is flow-controlled on its own (its own feed elements and agent).
        _wait(lambda: sum(1 for s in console.gui.feed_stats().values() if s["mode"] == "flow" and s["acked"]) >= 2,
              what="both pages acknowledging their feeds")
        _shot(page, "console_observer.png")
    finally:
        page.close()
    # A second plain client while the operator is connected is an observer too (server-side rule).
    assert not console.gui._roles.is_operator(None)


def test_session_records_actions(console, operator_page):
    page = operator_page
    if console._recording is None:
        pytest.skip("recorder not available in this build")
    page.locator("xpath=//label[normalize-space()='Participant id']/ancestor::div[.//input][1]//input").fill("P07")
    page.get_by_role("button", name="Start session (starts recording)").click()
    rec = _wait(lambda: console.recorder, what="recorder started")
    page.get_by_role("button", name="Cue: laughed").click()
    stage, b = _first_behaviour(console)
    page.get_by_role("button", name=b.label).first.click()
    _wait(lambda: "REC" in page.get_by_test_id("status").inner_text(), what="REC shown")
    events_path = Path(rec.events_path)
    page.get_by_role("button", name="Stop session").click()
    _wait(lambda: console.recorder is None, what="session stopped")
    kinds = [json.loads(line)["kind"] for line in events_path.read_text().splitlines() if line.strip()]
    for kind in ("session.started", "cue", "behaviour.triggered", "session.stopped"):
        assert kind in kinds, (kind, kinds)
    assert Path(rec.path).stat().st_size > 0


def test_malformed_stage_script_readable_error(tmp_path, browser):
    from woz_console.app import AppConfig, ConsoleApp
    bad = tmp_path / "stages"
    bad.mkdir()
    (bad / "intro.toml").write_text('[stage]\nid = "intro"\ntitle = "Intro"\norder = 1\n[[behaviours]]\nid = "x"\n'
                                    'label = "X"\nduration_s = "long"\n')
    app = ConsoleApp(AppConfig(port=free_port(), stage_scripts=bad, sessions_dir=tmp_path / "s", speak=False,
                               gui_fps=15.0), source=MovingSquareSource(fps=15.0), pipeline=ScriptedPipeline())
    try:
        assert "intro.toml" in app.stage_error
        app.start()
        page = browser.new_page()
        try:
            page.goto(_light(app.url))
            err = page.get_by_test_id("stage-error")
            err.wait_for(timeout=45000)
            text = err.inner_text()
            assert "intro.toml" in text and "duration_s" in text
            _shot(page, "console_stage_error.png")
        finally:
            page.close()
    finally:
        app.stop()


def test_skeleton_toggle_is_operator_only(console, operator_page):
    if console.skeleton is None:
        pytest.skip("skeleton baseline module not in this build")
    box = console.gui._skeleton_box
    assert box is not None
    # The operator ticks it: the app is asked (it may refuse with a reason if the model is absent).
    operator_page.get_by_text("Skeleton baseline (BlazePose)").click()
    _wait(lambda: console.skeleton.enabled or console.skeleton.view().error, what="skeleton toggle handled")
    if console.skeleton.enabled:
        console.set_skeleton(False)
        box.value = False


def test_without_the_feed_socket_the_feeds_go_through_viser_images(browser, tmp_path, monkeypatch):
    """No feed socket (it could not open): viser's own image elements carry the feeds, unthrottled."""
    import woz_console.gui.server as server_mod
    from woz_console.app import AppConfig, ConsoleApp

    def no_socket(*_a, **_k):
        raise OSError("test: no feed socket")

    monkeypatch.setattr(server_mod, "FeedSocket", no_socket)
    app = ConsoleApp(AppConfig(port=free_port(), sessions_dir=tmp_path, speak=False, gui_fps=10.0),
                     source=MovingSquareSource(fps=10.0), pipeline=ScriptedPipeline())
    app.start()
    page = browser.new_page()
    try:
        page.goto(_light(app.url))
        page.get_by_role("button", name="EMERGENCY STOP").wait_for(timeout=45000)
        feeds_js = "() => Array.from(document.images).filter(i => i.naturalWidth === 640).length"
        _wait(lambda: page.evaluate(feeds_js) >= 2, what="the two 640-px viser feed images")
        assert page.locator("canvas[data-woz-feed]").count() == 0
        _wait(lambda: "no flow control" in page.get_by_test_id("feed-info").inner_text(),
              what="the feed line saying the page is fed without flow control")
    finally:
        page.close()
        app.stop()
