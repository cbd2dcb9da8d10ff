"""The composition root with the real parts (synthetic source, paper pipeline, stage runner, recorder), no browser."""

from __future__ import annotations

import json

import pytest

from console_support import wait_until, free_port

pytestmark = pytest.mark.timeout(120)


def _wait(predicate, timeout_s: float = 60.0, what: str = "condition"):
    return wait_until(predicate, timeout_s, what, poll_s=0.1)


def test_real_parts_wired_end_to_end(tmp_path):
    from woz_console.app import AppConfig, ConsoleApp
    try:
        app = ConsoleApp(AppConfig(source="synthetic", port=free_port(), sessions_dir=tmp_path, speak=False))
    except ImportError as exc:  # a part is missing from this build
        pytest.skip(f"console parts unavailable: {exc}")
    if app.pipeline is None or app.runner is None or app._recording is None:
        pytest.skip(f"not all parts landed: {app.pipeline_note} {app.robot_note}")
    app.start()
    try:
        _wait(lambda: app.snapshot().frames_seen >= 5 and app.snapshot().result is not None, what="analysed frames")
        view = app.snapshot()
        assert view.source_kind == "synthetic" and view.pipeline_available and view.result.index >= 0
        app.start_session("P99", "A")
        rec = app.recorder
        stage = app.stages[0]
        app.start_stage(stage.id)
        app.trigger(stage.behaviours[0].id, source="button")
        app.add_note("integration test note")
        n0 = app.snapshot().frames_seen
        _wait(lambda: app.snapshot().frames_seen >= n0 + 5, what="frames while recording")
        app.stop_session()
        lines = [json.loads(x) for x in rec.events_path.read_text().splitlines() if x.strip()]
        kinds = [d["kind"] for d in lines]
        for kind in ("session.started", "stage.started", "behaviour.triggered", "note", "session.stopped"):
            assert kind in kinds, (kind, kinds)
        assert rec.frames_logged > 0 and rec.path.stat().st_size > 0
    finally:
        app.stop()
