"""Mutable records of a running loop and timer (kept under the runner's lock) and their snapshots."""

from __future__ import annotations

import threading

from woz_console.stages.schema import Loop, Timer
from woz_console.stages.state import LoopState, TimerState


class OwnedRLock:
    """An RLock that knows whether the calling thread holds it (so nested code defers publishing)."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._local = threading.local()

    def __enter__(self) -> "OwnedRLock":
        self._lock.acquire()
        self._local.depth = getattr(self._local, "depth", 0) + 1
        return self

    def __exit__(self, *exc: object) -> None:
        self._local.depth -= 1
        self._lock.release()

    def owned(self) -> bool:
        return getattr(self._local, "depth", 0) > 0


class ActiveLoop:
    """A loop in progress: which behaviour comes next and when (clock seconds)."""

    def __init__(self, loop: Loop, stage_id: str, started_s: float) -> None:
        self.loop, self.stage_id, self.started_s = loop, stage_id, started_s
        self.next_index = 0
        self.iterations = 0  # loop behaviours started so far
        self.next_due_s: float | None = started_s  # when to queue the next loop behaviour
        self.running = True
        self.end_reason = ""
        self.ended_s: float | None = None

    def snapshot(self, now: float) -> LoopState:
        end = now if self.running else (self.ended_s if self.ended_s is not None else now)
        elapsed = end - self.started_s
        remaining = max(0.0, self.loop.duration_s - elapsed) if self.running else 0.0
        return LoopState(self.loop.id, self.stage_id, self.loop.label, self.running, elapsed,
                         self.loop.duration_s, remaining, self.iterations, self.end_reason)


class TimerRun:
    """One operator timer: started/stopped clock times and whether "due" was announced."""

    def __init__(self, timer: Timer, stage_id: str) -> None:
        self.timer, self.stage_id = timer, stage_id
        self.started_s: float | None = None
        self.stopped_s: float | None = None
        self.due_published = False

    def snapshot(self, now: float) -> TimerState:
        t = self.timer
        if self.started_s is None:
            status, elapsed = "idle", 0.0
        elif self.stopped_s is not None:
            status, elapsed = "stopped", self.stopped_s - self.started_s
        else:
            elapsed = now - self.started_s
            status = "due" if elapsed >= t.due_after_s else "running"
        return TimerState(t.id, self.stage_id, t.label, status, elapsed, t.due_after_s, t.cue_behaviour)
