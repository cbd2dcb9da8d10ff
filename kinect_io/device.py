"""The Kinect v1 as a FrameSource: live registered RGB-D, sensor-lost status and reconnect."""

from __future__ import annotations

import enum
import logging
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Iterator

from kinect_io.errors import DeviceNotAvailable
from kinect_io.frames import CameraIntrinsics, RGBDFrame
from kinect_io.kinect.frames import DecodedPair, FramePairer, RawPair, decode_pair, to_rgbd
from kinect_io.kinect.packets import BAYER_640, DEPTH_11BIT, DEPTH_ENDPOINT, VIDEO_ENDPOINT, FrameAssembler
from kinect_io.kinect.tilt import LedState, TiltState
from kinect_io.registration import KINECT_V1_CALIBRATION, DepthCalibration
from kinect_io.source import FrameSource

log = logging.getLogger(__name__)


class SensorState(enum.Enum):
    STREAMING = "streaming"
    WAITING = "waiting"  # connected, no frame yet
    LOST = "sensor lost"  # unplugged / stalled; reconnecting
    CLOSED = "closed"


@dataclass(frozen=True)
class SensorStatus:
    """What the console shows about the device; delivered to listeners on every change."""

    state: SensorState
    message: str
    description: str = ""
    frames: int = 0
    packets_lost: int = 0
    frames_dropped: int = 0
    reconnects: int = 0
    t_wall_s: float = field(default_factory=time.time)

    @property
    def ok(self) -> bool:
        return self.state is SensorState.STREAMING


@dataclass(frozen=True)
class DeviceConfig:
    """Live-stream behaviour (defaults reasoned in docs/kinect.md)."""

    stall_timeout_s: float = 2.0  # no frame pair this long -> sensor lost (device hung or unplugged)
    reconnect_interval_s: float = 1.0
    queue_frames: int = 2  # live: the consumer gets the newest frames, never a backlog
    poll_s: float = 0.05


class DeviceControls:
    """Tilt, LED and accelerometer of whichever session is current (what the device panel drives).

    Methods raise DeviceNotAvailable with one line when the motor is unavailable or the sensor
    is lost; ``available`` / ``reason`` say so up front.
    """

    def __init__(self, source: "KinectSource") -> None:
        self._source = source

    def _motor(self):
        session = self._source._session
        if session is None:
            raise DeviceNotAvailable(f"Kinect: {self._source.status.message}")
        if session.motor is None:
            raise DeviceNotAvailable(f"Kinect tilt/LED unavailable: {session.motor_unavailable}")
        return session.motor

    @property
    def available(self) -> bool:
        s = self._source._session
        return s is not None and s.motor is not None

    @property
    def reason(self) -> str:
        s = self._source._session
        if s is None:
            return self._source.status.message
        return s.motor_unavailable or ""

    def set_tilt_deg(self, deg: float) -> None:
        self._motor().set_tilt_deg(deg)

    def set_led(self, led: LedState | int) -> None:
        self._motor().set_led(LedState(led))

    def read_state(self) -> TiltState:
        return self._motor().read_state()


class KinectSource(FrameSource):
    """Registered RGB-D frames from a Kinect v1.

    A pump thread reads packets, reassembles and pairs frames; iteration decodes them (unpack,
    demosaic, register). When the device goes away the source keeps running: iteration yields
    nothing, ``status`` turns to LOST ("sensor lost"), listeners hear of it, and the source
    reconnects by itself when the device returns. ``t_s`` is host-monotonic seconds since the
    source opened, so it keeps increasing across reconnects.
    """

    kind = "device"

    def __init__(self, connect: Callable[[], object], *, intrinsics: CameraIntrinsics | None = None,
                 calibration: DepthCalibration = KINECT_V1_CALIBRATION, config: DeviceConfig = DeviceConfig(),
                 description: str = "kinect") -> None:
        super().__init__(realtime=True, loop=False)
        self._connect = connect
        self._calibration = calibration
        self._intrinsics = intrinsics or calibration.color
        self.config = config
        self.description = description
        self._queue: queue.Queue[RawPair] = queue.Queue(maxsize=config.queue_frames)
        self._listeners: list[Callable[[SensorStatus], None]] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._t0 = time.monotonic()
        self._frames_out = 0
        self.last_decoded: DecodedPair | None = None
        self._pairs = 0
        self._reconnects = 0
        self._session = connect()  # fails here, with one line, when there is no usable device
        self._status = SensorStatus(SensorState.WAITING, "connected, waiting for frames",
                                    getattr(self._session, "description", ""))
        self.controls = DeviceControls(self)
        self._thread = threading.Thread(target=self._pump, name="kinect-pump", daemon=True)
        self._thread.start()

    # -- FrameSource -------------------------------------------------------------------------
    @property
    def nominal_fps(self) -> float:
        return 30.0

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intrinsics

    @property
    def session(self):
        """The current device session (None while lost)."""
        return self._session

    def frames(self) -> Iterator[RGBDFrame]:
        # Live: frames are already paced by the device; no timestamp pacing, no looping.
        return self._frames()

    __iter__ = frames

    def _frames(self) -> Iterator[RGBDFrame]:
        while not self._closed:
            try:
                pair = self._queue.get(timeout=0.2)
            except queue.Empty:
                continue
            decoded = decode_pair(pair, calibration=self._calibration, intrinsics=self._intrinsics)
            frame = to_rgbd(decoded, index=self._frames_out, calibration=self._calibration,
                            intrinsics=self._intrinsics)
            self._frames_out += 1
            self.last_decoded = decoded  # the same frame in the device's terms (for raw recorders)
            yield frame

    def close(self) -> None:
        if self._closed:
            return
        super().close()
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=3.0)
        self._drop_session()
        self._set_status(SensorState.CLOSED, "closed")

    # -- status ------------------------------------------------------------------------------
    @property
    def status(self) -> SensorStatus:
        return self._status

    def add_status_listener(self, callback: Callable[[SensorStatus], None]) -> None:
        """Call ``callback(status)`` on every change (from the pump thread: keep it short)."""
        with self._lock:
            self._listeners.append(callback)

    def _set_status(self, state: SensorState, message: str, stats=None) -> None:
        s = self._session
        new = SensorStatus(state, message, getattr(s, "description", self._status.description),
                           frames=self._pairs, packets_lost=stats[0] if stats else self._status.packets_lost,
                           frames_dropped=stats[1] if stats else self._status.frames_dropped,
                           reconnects=self._reconnects)
        changed = (new.state, new.message) != (self._status.state, self._status.message)
        self._status = new
        if changed:
            log.info("Kinect: %s (%s)", state.value, message)
            with self._lock:
                listeners = list(self._listeners)
            for cb in listeners:
                try:
                    cb(new)
                except Exception:  # noqa: BLE001 - a listener's bug must not stop the stream
                    log.exception("Kinect status listener failed")

    # -- pump thread -------------------------------------------------------------------------
    def _drop_session(self) -> None:
        s, self._session = self._session, None
        if s is not None:
            s.close()

    def _pump(self) -> None:
        while not self._stop.is_set():
            if self._session is None:
                self._reconnect_loop()
                continue
            try:
                self._stream(self._session)
            except DeviceNotAvailable as exc:
                if self._stop.is_set():
                    return
                self._drop_session()
                self._set_status(SensorState.LOST, f"sensor lost: {exc}")
            except Exception as exc:  # noqa: BLE001 - unexpected: report, then try again
                log.exception("Kinect stream failed")
                self._drop_session()
                self._set_status(SensorState.LOST, f"sensor lost: {type(exc).__name__}: {exc}")

    def _reconnect_loop(self) -> None:
        while not self._stop.wait(self.config.reconnect_interval_s):
            try:
                session = self._connect()
            except DeviceNotAvailable as exc:
                self._set_status(SensorState.LOST, f"sensor lost, reconnecting: {exc}")
                continue
            self._session = session
            self._reconnects += 1
            self._set_status(SensorState.WAITING, "reconnected, waiting for frames")
            return

    def _stream(self, session) -> None:
        depth = FrameAssembler(DEPTH_11BIT)
        video = FrameAssembler(BAYER_640)
        assemblers = {DEPTH_ENDPOINT: depth, VIDEO_ENDPOINT: video}
        pairer = FramePairer()
        last_pair = time.monotonic()
        while not self._stop.is_set():
            packets = session.iso.poll(self.config.poll_s)
            now = time.monotonic()
            for ep, pkt in packets:
                asm = assemblers.get(ep)
                raw = asm.feed(pkt) if asm is not None else None
                if raw is None:
                    continue
                pair = pairer.push(raw, now - self._t0)
                if pair is None:
                    continue
                last_pair = now
                self._pairs += 1
                if self._queue.full():  # live: drop the oldest, keep the newest
                    try:
                        self._queue.get_nowait()
                    except queue.Empty:
                        pass
                self._queue.put_nowait(pair)
                stats = (depth.stats.packets_lost + video.stats.packets_lost,
                         depth.stats.frames_dropped + video.stats.frames_dropped)
                self._set_status(SensorState.STREAMING, "streaming", stats)
            if now - last_pair > self.config.stall_timeout_s:
                raise DeviceNotAvailable(f"no frames for {self.config.stall_timeout_s:.0f} s")


def open_kinect(arg: str = "", *, realtime: bool = True, loop: bool = False,
                intrinsics: CameraIntrinsics | None = None, calibration: DepthCalibration | None = None,
                firmware: str | None = None, config: DeviceConfig = DeviceConfig()) -> KinectSource:
    """``kinect`` / ``kinect:INDEX`` (a real device) or ``kinect:fake[:SPEC]`` (the protocol simulator
    playing SPEC, default ``synthetic``, through the real packet/command code).

    ``realtime`` and ``loop`` are accepted for the open_source signature; a live device is
    always real time and never loops. Raises DeviceNotAvailable with one line when no usable
    Kinect is attached (absent, no permission, busy).
    """
    from kinect_io.usb import session as usb_session

    calibration = calibration or KINECT_V1_CALIBRATION
    arg = (arg or "").strip()
    if arg == "fake" or arg.startswith("fake:"):
        # The protocol simulator playing a scene (default: the synthetic study session); the
        # synthetic renderer's colour intrinsics are the simulated camera's.
        from kinect_io.frames import KINECT_V1_INTRINSICS
        from kinect_io.usb.fake import scene_from_source

        scene_spec = arg.partition(":")[2] or "synthetic"
        from kinect_io.usb.fake import FakeKinectHardware

        connect = _fake_connector(FakeKinectHardware(accel_follows_tilt=True),
                                  scene=scene_from_source(scene_spec, calibration))
        intrinsics = intrinsics or KINECT_V1_INTRINSICS
        description = f"kinect:fake (simulated Kinect 1414 playing {scene_spec})"
    else:
        def connect():
            return usb_session.connect(arg, firmware_path=firmware)
        description = f"kinect:{arg}" if arg else "kinect"
    return KinectSource(connect, intrinsics=intrinsics, calibration=calibration, config=config,
                        description=description)


def _fake_connector(hw=None, **iso_kwargs):
    """A connect() over the simulated hardware (kinect_io/usb/fake.py), paced at 30 fps."""
    from kinect_io.usb import fake, session as usb_session

    hw = hw or fake.FakeKinectHardware()
    backend = fake.FakeBackend(hw)
    iso_kwargs.setdefault("realtime", True)

    def connect():
        return usb_session.connect("", backend=backend,
                                   camera_opener=lambda k: fake.FakeCameraLink(k.camera, hw, iso_kwargs))
    connect.hardware = hw  # type: ignore[attr-defined]
    return connect
