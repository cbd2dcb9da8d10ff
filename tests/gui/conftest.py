"""Fixtures for the browser tests: a small paced frame source, headless Chromium, an in-process console."""

from __future__ import annotations

import os
import shutil
import socket
import tempfile
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest

from kinect_io.frames import CameraIntrinsics, RGBDFrame
from kinect_io.source import FrameSource

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--use-gl=swiftshader",
                 "--enable-unsafe-swiftshader"]
ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts"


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


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def browser():
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian chromium (/usr/bin/chromium) is not installed")
    sync_api = pytest.importorskip("playwright.sync_api")
    ARTIFACTS.mkdir(exist_ok=True)
    user_dir = tempfile.mkdtemp(prefix="woz-chromium-")
    with sync_api.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(user_dir, executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                                                   headless=True, viewport={"width": 1600, "height": 1000})
        try:
            yield ctx
        finally:
            ctx.close()
            shutil.rmtree(user_dir, ignore_errors=True)


@pytest.fixture
def page(browser):
    pg = browser.new_page()
    yield pg
    pg.close()
