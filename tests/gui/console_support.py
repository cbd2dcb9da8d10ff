"""Helpers for the console tests: a small paced frame source, a scripted pipeline, ports, screenshots."""

from __future__ import annotations

import socket
import time
from pathlib import Path
from typing import Iterator

import numpy as np

from kinect_io.frames import CameraIntrinsics, RGBDFrame
from kinect_io.source import FrameSource

from browser_support import ARTIFACTS


class MovingSquareSource(FrameSource):
    """640x480 frames of a lit room wall with a square moving across (cheap to make, easy to see)."""

    kind = "synthetic"
    description = "test:moving-square"

    def __init__(self, *, n_frames: int | None = None, fps: float = 30.0, realtime: bool = True) -> None:
        super().__init__(realtime=realtime, loop=False)
        self._n, self._fps = n_frames, fps
        self._intr = CameraIntrinsics()
        yy, xx = np.mgrid[0:480, 0:640]
        self._bg = np.stack([(xx * 60 // 640 + 40), (yy * 60 // 480 + 50), np.full_like(xx, 70)], -1).astype(np.uint8)
        self._depth = np.full((480, 640), 3.0, np.float32)

    @property
    def nominal_fps(self) -> float:
        return self._fps

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intr

    def _frames(self) -> Iterator[RGBDFrame]:
        i = 0
        while not self._closed and (self._n is None or i < self._n):
            rgb = self._bg.copy()
            x = 40 + (i * 7) % 520
            rgb[180:300, x:x + 80] = (230, 190, 160)
            depth = self._depth.copy()
            depth[180:300, x:x + 80] = 1.8
            yield RGBDFrame(rgb, depth, i / self._fps, i, self._intr)
            i += 1


def wait_until(predicate, timeout_s: float = 20.0, what: str = "condition", poll_s: float = 0.1):
    """Poll predicate until it returns something true (returned), else fail naming what."""
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        value = predicate()
        if value:
            return value
        time.sleep(poll_s)
    raise AssertionError(f"timed out waiting for {what}")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class ScriptedPipeline:
    """Stands in for the paper's pipeline where a test needs a known answer on screen: boxes on
    the moving square, and one static pose (upper T, lower N, lean back, arms N: Table II says
    III / 8) from t = 1 s on. Its classification comes from the one Table II implementation."""

    def __init__(self) -> None:
        self.reinit_requests = 0
        self._pose = None

    def request_reinitialise(self) -> None:
        self.reinit_requests += 1

    def process(self, frame: RGBDFrame):
        from kinect_io.body import MODEL_PARTS, Ellipsoid
        from woz_console.perception.table_ii import classify
        from woz_console.perception.types import (Accessibility, BodyParts, Box, EllipsoidModel, Feature,
                                                  Foreground, FrameResult, NisaFeatures, StaticPose)
        mask = frame.depth_m < 2.5
        box = Box.from_mask(mask)
        fg = Foreground(mask=mask, found=box is not None, person_depth_m=1.8, n_people=1)
        boxes = {"head": box, "upper_trunk": None}
        parts = BodyParts(labels=np.zeros(mask.shape, np.uint8), boxes=boxes)
        new = None
        if frame.t_s >= 1.0 and self._pose is None:
            level, finer, arms = classify("T", "N", "back", "N", "N")
            feats = NisaFeatures(Feature("T", measure_deg=1.2, margin=1.8), Feature("N", measure_deg=8.0, margin=5.0),
                                 Feature("back", measure_deg=-9.0, margin=4.0), Feature("N", measure_m=0.02, margin=0.03),
                                 Feature("N", measure_m=0.01, margin=0.04), Feature(str(arms)))
            model = EllipsoidModel({name: Ellipsoid(np.array([0.1 * i - 0.3, 0.0, 1.8]), np.array([0.05, 0.1, 0.05]),
                                                    np.eye(3), estimated=(i == 3))
                                    for i, name in enumerate(MODEL_PARTS)})
            self._pose = StaticPose(1, 0.0, frame.t_s, None, model, feats, Accessibility(str(level), finer),
                                    frame.index)
            new = self._pose
        pts = np.array([[0.0, 0.0, 1.8], [0.1, 0.1, 1.8]], np.float32)
        return FrameResult(index=frame.index, t_s=frame.t_s, foreground=fg, parts=parts, initialisation=None,
                           init_state="done", held_s=frame.t_s, static_pose=self._pose, new_static_pose=new,
                           points_cam_m=pts, points_part=np.array([1, 2], np.uint8))


def screenshot(page, name: str) -> Path | None:
    """Save artifacts/NAME; falls back to CDP capture (no font wait) when the page is slow under load."""
    import base64
    path = ARTIFACTS / name
    try:
        page.screenshot(path=str(path), timeout=10000)
        return path
    except Exception:  # noqa: BLE001 - Playwright waits for web fonts; CDP does not
        pass
    try:
        cdp = page.context.new_cdp_session(page)
        data = cdp.send("Page.captureScreenshot", {"format": "png"})["data"]
        path.write_bytes(base64.b64decode(data))
        return path
    except Exception as exc:  # noqa: BLE001 - the artefact is for people; assertions are the test
        print(f"screenshot {name} skipped: {exc}")
        return None
