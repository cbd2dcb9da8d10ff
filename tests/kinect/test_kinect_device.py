"""KinectSource end to end on the protocol simulator: frames, losses, unplug and reconnect."""

import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from kinect_io.device import DeviceConfig, KinectSource, SensorState, _fake_connector
from kinect_io.errors import DeviceNotAvailable
from kinect_io.kinect.tilt import LedState
from kinect_io.registration import raw_to_meters
from kinect_io.source import open_source
from kinect_io.usb import fake

ROOT = Path(__file__).resolve().parents[2]
FAST = DeviceConfig(stall_timeout_s=0.5, reconnect_interval_s=0.05, poll_s=0.01)


def _source(hw=None, **iso):
    hw = hw or fake.FakeKinectHardware()
    iso.setdefault("realtime", False)
    return KinectSource(_fake_connector(hw, **iso), config=FAST), hw


def _take(src, n, timeout_s=10.0):
    out, deadline = [], time.monotonic() + timeout_s
    it = iter(src)
    while len(out) < n and time.monotonic() < deadline:
        out.append(next(it))
    return out


def test_frames_are_registered_rgbd_matching_the_scene():
    src, hw = _source()
    try:
        frames = _take(src, 3)
        f = frames[-1]
        assert src.kind == "device" and src.is_live
        assert f.rgb.shape == (480, 640, 3) and f.depth_m.dtype == np.float32
        rgb, raw = fake.default_scene(0)
        wall_m = float(raw_to_meters(np.array([800], np.uint16))[0])
        box_m = float(raw_to_meters(np.array([600], np.uint16))[0])
        d = f.depth_m[f.depth_m > 0]
        # after registration both surfaces are there; the colour camera is ~1 deg rotated and
        # 1 cm behind the IR camera (Burrus), so z along the colour axis differs by a few cm
        assert np.isclose(d, wall_m, atol=0.04).mean() > 0.5 and np.isclose(d, box_m, atol=0.04).mean() > 0.05
        assert d.size > 0.7 * 480 * 640  # most colour pixels get a depth
        assert np.abs(f.rgb[240, 320].astype(int) - rgb[240, 320]).max() <= 4
        assert [x.index for x in frames] == [0, 1, 2]
        assert all(b.t_s > a.t_s for a, b in zip(frames, frames[1:]))
        assert src.status.state is SensorState.STREAMING
        assert src.last_decoded is not None and src.last_decoded.raw_u16.shape == (480, 640)
    finally:
        src.close()
    assert src.status.state is SensorState.CLOSED


def test_lost_packets_are_tolerated_and_counted():
    rng = np.random.default_rng(0)
    src, hw = _source(drop=lambda ep, seq: rng.random() < 0.002)
    try:
        frames = _take(src, 6)
        assert len(frames) == 6
        assert src.status.packets_lost > 0
    finally:
        src.close()


def test_unplug_reports_sensor_lost_then_reconnects():
    src, hw = _source(realtime=True)
    seen = []
    lost = threading.Event()
    back = threading.Event()

    def listener(status):
        seen.append(status.state)
        if status.state is SensorState.LOST:
            lost.set()
        if lost.is_set() and status.state is SensorState.STREAMING:
            back.set()
    src.add_status_listener(listener)
    try:
        before = _take(src, 3)
        hw.unplug()
        assert lost.wait(5.0), seen
        assert "sensor lost" in src.status.message and src.session is None
        with pytest.raises(DeviceNotAvailable, match="sensor lost"):
            src.controls.set_tilt_deg(5)
        time.sleep(0.2)  # still unplugged: reconnect attempts fail quietly, nothing is yielded
        assert src.status.state is SensorState.LOST and "no Kinect v1 found" in src.status.message
        hw.replug()
        assert back.wait(5.0), seen
        after = _take(src, 3)
        assert after[0].t_s > before[-1].t_s and after[0].index > before[-1].index
        assert src.status.reconnects == 1
        assert hw.depth_streaming  # the init sequence ran again on the new device
    finally:
        src.close()


def test_device_controls_drive_the_motor():
    src, hw = _source()
    try:
        assert src.controls.available and src.controls.reason == ""
        src.controls.set_tilt_deg(-10)
        src.controls.set_led(LedState.RED)
        st = src.controls.read_state()
        assert hw.tilt_deg == -10 and hw.led == LedState.RED and st.motor_tilt_deg == -10
    finally:
        src.close()


def test_stall_without_unplug_is_sensor_lost():
    src, hw = _source()
    lost = []
    src.add_status_listener(lambda s: lost.append(s.message) if s.state is SensorState.LOST else None)
    try:
        _take(src, 2)
        hw.registers[0x06] = 0  # the camera stops sending depth (a hung device)
        deadline = time.monotonic() + 5
        while not lost and time.monotonic() < deadline:
            time.sleep(0.02)
        assert lost and "no frames" in lost[0]
        # the reconnect re-runs the start sequence, so this simulated camera streams again
        # (frames already queued before the stall may come first: wait for the restart itself)
        frames = _take(src, 2)
        deadline = time.monotonic() + 10
        while not hw.depth_streaming and time.monotonic() < deadline:
            frames += _take(src, 1)
        assert len(frames) >= 2 and hw.depth_streaming
    finally:
        src.close()


def test_open_source_kinect_without_device_is_one_line():
    try:
        src = open_source("kinect")
    except DeviceNotAvailable as exc:
        msg = str(exc)
        assert msg and "\n" not in msg and "Kinect" in msg
    else:  # a machine with a real Kinect attached
        src.close()
        pytest.skip("a Kinect is attached")


@pytest.mark.parametrize("argv", [["analyze", "kinect", "--out", "x.jsonl"],
                                  ["record", "kinect", "--out", "x.rrd", "--duration", "1"]])
def test_cli_prints_one_line_without_device(tmp_path, argv):
    proc = subprocess.run([sys.executable, "-m", "woz_console", *argv],
                          capture_output=True, text=True, timeout=60, cwd=tmp_path,
                          env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    if "Kinect attached" in proc.stdout:
        pytest.skip("a Kinect is attached")
    assert proc.returncode != 0
    err = proc.stderr.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1 and "Kinect v1" in err, err


def test_kinect_fake_spec_opens_the_simulator():
    src = open_source("kinect:fake")
    try:
        assert src.kind == "device" and "fake" in src.description
        assert len(_take(src, 1)) == 1
    finally:
        src.close()
