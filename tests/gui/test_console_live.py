"""The feed stays live when the analysis falls behind: newest frame shown, newest frame analysed, every frame recorded."""

from __future__ import annotations

import threading
import time

import pytest

from console_support import wait_until, MovingSquareSource, ScriptedPipeline, free_port

pytestmark = pytest.mark.timeout(90)


class SlowPipeline(ScriptedPipeline):
    """The scripted answer, but each frame costs ``delay_s`` (a loaded machine); one frame can hang."""

    def __init__(self, delay_s: float, *, hang_on: int | None = None, hang_s: float = 0.0) -> None:
        super().__init__()
        self.delay_s, self.hang_on, self.hang_s = delay_s, hang_on, hang_s
        self.analysed: list[int] = []

    def process(self, frame):
        time.sleep(self.hang_s if self.hang_on is not None and len(self.analysed) == self.hang_on else self.delay_s)
        self.analysed.append(frame.index)
        return super().process(frame)


class FakeRecorder:
    """Stands in for SessionRecorder.log_frame: which frames arrived, with or without analysis."""

    path = "fake.rrd"
    size_bytes = 0

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.frames: dict[int, bool] = {}
        self.duplicates = 0

    def log_frame(self, frame, result, *, block: bool = False) -> None:
        with self.lock:
            if frame.index in self.frames:
                self.duplicates += 1
            self.frames[frame.index] = result is not None


def _wait(predicate, timeout_s: float = 20.0, what: str = "condition"):
    return wait_until(predicate, timeout_s, what, poll_s=0.05)


def _app(pipeline, source, tmp_path, **kw):
    from woz_console.app import AppConfig, ConsoleApp
    app = ConsoleApp(AppConfig(port=free_port(), sessions_dir=tmp_path, speak=False, **kw),
                     source=source, pipeline=pipeline)
    return app


def test_slow_analysis_does_not_slow_the_feed_and_every_frame_is_recorded(tmp_path):
    pipeline = SlowPipeline(0.15, hang_on=6, hang_s=1.6)  # ~6 fps analysis, then one 1.6 s hang
    app = _app(pipeline, MovingSquareSource(fps=30.0), tmp_path)
    recorder = FakeRecorder()
    app._recorder = recorder  # noqa: SLF001 - the recorder's own API is tested in tests/recording
    app.start()
    try:
        _wait(lambda: app.snapshot().result is not None, what="a first analysis")
        v0, t0 = app.snapshot(), time.monotonic()
        time.sleep(3.0)
        v1, t1 = app.snapshot(), time.monotonic()
        # The feed runs at the source's pace, not the analysis's.
        source_fps = (v1.frames_seen - v0.frames_seen) / (t1 - t0)
        analysis_fps = (v1.frames_analysed - v0.frames_analysed) / (t1 - t0)
        assert source_fps > 20.0, source_fps
        assert analysis_fps < 10.0, analysis_fps
        assert v1.frames_skipped > 0 and v1.frames_skipped >= v1.frames_seen - v1.frames_analysed - 10
        # The boxes shown are from an older frame, and the view says which.
        assert v1.result.index <= v1.frame.index and v1.result_wall_s <= v1.frame_wall_s
        # The pipeline took the newest frame when it was free: gaps between analysed frames.
        gaps = [b - a for a, b in zip(pipeline.analysed, pipeline.analysed[1:])]
        assert max(gaps) >= 3, gaps
        # A 1.6 s analysis hang is not a stale feed: no E-stop.
        assert v1.sensor_state == "ok"
        assert "estop" not in [r.event.kind for r in app.events]
    finally:
        app._recorder = None  # noqa: SLF001 - stop() must not close the fake
        app.stop()
    with recorder.lock:
        indices = sorted(recorder.frames)
        analysed = {i for i, has in recorder.frames.items() if has}
    # Every source frame reached the recorder once (a gap-free run), the analysed ones with their result.
    assert indices == list(range(indices[0], indices[-1] + 1)), "frames missing from the recording"
    assert recorder.duplicates == 0
    assert analysed and analysed <= set(pipeline.analysed)
    assert len(analysed) < len(indices)


def test_fast_file_replay_still_analyses_every_frame(tmp_path):
    pipeline = SlowPipeline(0.005)
    app = _app(pipeline, MovingSquareSource(n_frames=40, realtime=False), tmp_path, fast=True)
    app.start()
    try:
        _wait(lambda: app.snapshot().source_ended, what="the end of the replay")
        view = app.snapshot()
    finally:
        app.stop()
    assert pipeline.analysed == list(range(40))
    assert view.frames_skipped == 0 and view.frames_analysed == 40 and view.frames_seen == 40
