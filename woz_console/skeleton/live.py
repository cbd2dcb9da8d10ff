"""The skeleton baseline beside the live pipeline: a worker thread on the newest frame, never slowing the feed.

The console and recorder ask `LiveSkeleton` for its newest `SkeletonView`. Frames are offered
with `submit(frame, result)` from the source thread (non-blocking: a newer frame replaces one
not yet processed), except the frame our pipeline detected a static pose on, which is always
classified, so every static pose carries the skeleton's level beside ours.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import Callable

from kinect_io.frames import RGBDFrame
from woz_console.perception.types import Accessibility, FrameResult
from woz_console.skeleton.baseline import SkeletonBaseline, SkeletonResult


@dataclass(frozen=True, eq=False)
class SkeletonView:
    """What the console shows of the skeleton: the newest frame's result, and its level for each of our static poses.

    pose_levels: our pose_id -> the skeleton's Accessibility on that pose's detection frame.
    error: why the baseline is not running (optional extra / model missing), else "".
    """

    enabled: bool = False
    latest: SkeletonResult | None = None
    pose_levels: dict[int, Accessibility] = field(default_factory=dict)
    frames_processed: int = 0
    error: str = ""


class LiveSkeleton:
    """Runs SkeletonBaseline on its own thread. `enabled` toggles it (off = no cost at all)."""

    def __init__(self, *, make_baseline: Callable[[], SkeletonBaseline] = SkeletonBaseline,
                 on_result: Callable[[RGBDFrame, SkeletonResult, int | None], None] | None = None) -> None:
        """on_result(frame, result, pose_id or None) is called on the worker thread (e.g. the recorder)."""
        self._make = make_baseline
        self._baseline: SkeletonBaseline | None = None
        self._on_result = on_result
        self._lock = threading.Condition()
        self._pending: tuple[RGBDFrame, FrameResult | None] | None = None
        self._pose_frames: list[tuple[RGBDFrame, FrameResult]] = []
        self._view = SkeletonView()
        self._stop = False
        self._thread: threading.Thread | None = None

    # -- control (any thread) ---------------------------------------------------------------------
    @property
    def enabled(self) -> bool:
        return self._view.enabled

    def set_enabled(self, on: bool) -> str:
        """Switch on/off; returns "" or the reason it cannot run (shown to the operator)."""
        with self._lock:
            if on and self._baseline is None:
                try:
                    self._baseline = self._make()
                except Exception as exc:  # InputError: the optional extra or the model is missing
                    self._view = SkeletonView(enabled=False, error=str(exc))
                    return str(exc)
            self._view = SkeletonView(enabled=on, latest=self._view.latest if on else None,
                                      pose_levels=self._view.pose_levels, frames_processed=self._view.frames_processed)
            if on and self._thread is None:
                self._thread = threading.Thread(target=self._run, name="skeleton-baseline", daemon=True)
                self._thread.start()
            self._lock.notify_all()
        return ""

    def view(self) -> SkeletonView:
        with self._lock:
            return self._view

    def submit(self, frame: RGBDFrame, result: FrameResult | None) -> None:
        """Offer a frame (source thread; never blocks). Static-pose frames are queued, others replace."""
        if not self._view.enabled:
            return
        with self._lock:
            if result is not None and result.new_static_pose is not None:
                self._pose_frames.append((frame, result))
            else:
                self._pending = (frame, result)
            self._lock.notify_all()

    def close(self) -> None:
        with self._lock:
            self._stop = True
            self._lock.notify_all()
        if self._thread is not None:
            self._thread.join(timeout=3.0)

    # -- worker -----------------------------------------------------------------------------------
    def _run(self) -> None:
        while True:
            with self._lock:
                while not self._stop and not (self._view.enabled and (self._pose_frames or self._pending)):
                    self._lock.wait(timeout=0.5)
                if self._stop:
                    return
                if self._pose_frames:
                    frame, result = self._pose_frames.pop(0)
                else:
                    frame, result = self._pending  # type: ignore[misc]
                    self._pending = None
                baseline = self._baseline
            assert baseline is not None
            if result is None or result.foreground is None:
                continue
            up = result.initialisation.up_cam if result.initialisation is not None else None
            res = baseline.process(frame, result.foreground, up_cam=up)
            pose_id = result.new_static_pose.pose_id if result.new_static_pose is not None else None
            with self._lock:
                levels = dict(self._view.pose_levels)
                if pose_id is not None:
                    levels[pose_id] = res.accessibility
                self._view = SkeletonView(enabled=self._view.enabled, latest=res, pose_levels=levels,
                                          frames_processed=self._view.frames_processed + 1)
            if self._on_result is not None:
                try:
                    self._on_result(frame, res, pose_id)
                except Exception:  # noqa: BLE001 - a recorder problem must not stop the baseline
                    pass
