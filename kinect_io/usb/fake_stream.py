"""The simulated Kinect's isochronous stream: scenes turned into packets as the camera sends them."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from kinect_io.kinect.color import rgb_to_grbg_mosaic
from kinect_io.kinect.depth import pack_11bit
from kinect_io.kinect.packets import BAYER_640, DEPTH_11BIT, DEPTH_ENDPOINT, VIDEO_ENDPOINT, frame_to_packets
from kinect_io.usb import camera as cam_proto
from kinect_io.usb import discovery as ids
from kinect_io.usb.iso_stream import SensorLost


SceneFn = Callable[[int], tuple[np.ndarray, np.ndarray]]  # frame index -> (rgb HxWx3, raw depth u16 HxW)


def default_scene(i: int) -> tuple[np.ndarray, np.ndarray]:
    """A flat wall at raw disparity 800 with a nearer box that slides; a colour ramp."""
    h, w = 480, 640
    raw = np.full((h, w), 800, np.uint16)
    x0 = 100 + (i * 4) % 300
    raw[150:350, x0:x0 + 120] = 600
    raw[:, :8] = 2047  # the Kinect's blind left columns
    rgb = np.zeros((h, w, 3), np.uint8)
    rgb[..., 0] = np.linspace(40, 220, w, dtype=np.uint8)[None, :]
    rgb[..., 1] = np.linspace(30, 200, h, dtype=np.uint8)[:, None]
    rgb[..., 2] = 90
    return rgb, raw


def scene_from_source(spec: str = "synthetic", calibration=None) -> SceneFn:
    """A scene that plays any FrameSource (default: the synthetic study session) as the camera
    would see it: registered depth is un-registered into the IR camera and quantised to raw
    disparity (kinect_io.registration), colour is passed through."""
    from kinect_io.registration import KINECT_V1_CALIBRATION, meters_to_raw, unregister_depth_from_color
    from kinect_io.source import open_source

    calibration = calibration or KINECT_V1_CALIBRATION
    frames = iter(open_source(spec, realtime=False, loop=True))

    def scene(_i: int) -> tuple[np.ndarray, np.ndarray]:
        f = next(frames)
        depth_cam_m = unregister_depth_from_color(f.depth_m, calibration, f.intrinsics)
        raw = meters_to_raw(depth_cam_m, calibration.disparity).astype(np.uint16)
        return np.ascontiguousarray(f.rgb), raw
    return scene


@dataclass
class FakeIsoPacketSource:
    """Packets of both streams as the camera sends them, while its registers say it streams.

    ``drop(endpoint, seq)`` may return True to lose a packet (never resent, like USB iso).
    Paced at ``fps`` when ``realtime``; otherwise each poll returns the next frame's packets.
    """

    hw: "FakeKinectHardware"  # noqa: F821 - kinect_io.usb.fake
    scene: SceneFn = default_scene
    fps: float = 30.0
    realtime: bool = False
    drop: Callable[[int, int], bool] | None = None
    frames_sent: int = 0

    def __post_init__(self) -> None:
        self._seq = {DEPTH_ENDPOINT: 0, VIDEO_ENDPOINT: 0}
        self._t0 = time.monotonic()
        self._closed = False

    def _frame_packets(self, i: int) -> list[tuple[int, bytes]]:
        rgb, raw = self.scene(i)
        ts = (i * 2_000_000) & 0xFFFFFFFF
        out: list[tuple[int, bytes]] = []
        streams = []
        if self.hw.depth_streaming:
            streams.append((DEPTH_ENDPOINT, frame_to_packets(DEPTH_11BIT, pack_11bit(raw),
                                                             seq0=self._seq[DEPTH_ENDPOINT], timestamp=ts)))
        if self.hw.video_streaming:
            streams.append((VIDEO_ENDPOINT, frame_to_packets(BAYER_640, rgb_to_grbg_mosaic(rgb).tobytes(),
                                                             seq0=self._seq[VIDEO_ENDPOINT], timestamp=ts)))
        for ep, pkts in streams:
            self._seq[ep] = (self._seq[ep] + len(pkts)) & 0xFF
            for p in pkts:
                if self.drop is None or not self.drop(ep, p[5]):
                    out.append((ep, p))
        return out

    def poll(self, timeout_s: float) -> list[tuple[int, bytes]]:
        if self._closed:
            raise SensorLost("fake Kinect stream closed")
        if not self.hw.plugged:
            raise SensorLost("Kinect unplugged (USB device gone)")
        if not (self.hw.depth_streaming or self.hw.video_streaming):
            time.sleep(min(timeout_s, 0.01))
            return []
        if self.realtime:
            due = (time.monotonic() - self._t0) * self.fps
            if self.frames_sent >= due:
                time.sleep(min(timeout_s, max(0.0, (self.frames_sent + 1 - due) / self.fps)))
                return []
        pkts = self._frame_packets(self.frames_sent)
        self.frames_sent += 1
        return pkts

    def close(self) -> None:
        self._closed = True


@dataclass
class FakeCameraLink:
    """What connect() gets for the camera in the simulation: pyusb control + fake iso."""

    dev: object
    hw: "FakeKinectHardware"  # noqa: F821 - kinect_io.usb.fake
    iso_kwargs: dict = field(default_factory=dict)

    @property
    def control(self):
        return cam_proto.PyusbControl(self.dev)

    def iso_source(self, config=None):
        return FakeIsoPacketSource(self.hw, **self.iso_kwargs)

    def close(self) -> None:
        ids.release(self.dev)
