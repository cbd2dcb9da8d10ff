"""The device panel wiring (tilt slider, LED dropdown, readout) on the simulator, without a browser."""

import contextlib
import time
from types import SimpleNamespace

from kinect_io.device import DeviceConfig, KinectSource, _fake_connector
from kinect_io.kinect.tilt import LedState
from kinect_io.usb import fake
from woz_console.gui.device_panel import add_device_panel, format_readout


class _Handle(SimpleNamespace):
    def on_update(self, cb):
        self.cb = cb
        return cb


class _Gui:
    """Records the calls the panel makes on viser's GuiApi (same names and keywords)."""

    def __init__(self):
        self.handles = {}

    @contextlib.contextmanager
    def add_folder(self, label, order=None):
        yield

    def add_markdown(self, content, **kw):
        self.handles["md"] = h = _Handle(content=content)
        return h

    def add_slider(self, label, min, max, step, initial_value, **kw):
        self.handles["tilt"] = h = _Handle(value=initial_value, min=min, max=max)
        return h

    def add_dropdown(self, label, options, initial_value=None, **kw):
        self.handles["led"] = h = _Handle(value=initial_value, options=options)
        return h


def test_panel_drives_tilt_and_led_and_shows_accel():
    hw = fake.FakeKinectHardware(accel_counts=(0, 790, 216))
    src = KinectSource(_fake_connector(hw, realtime=False), config=DeviceConfig(poll_s=0.01))
    gui = _Gui()
    panel = add_device_panel(gui, src, can_control=lambda client: client != "observer")
    try:
        h = gui.handles
        assert (h["tilt"].min, h["tilt"].max) == (-31.0, 31.0) and "red" in h["led"].options
        h["tilt"].value = 15.0
        h["tilt"].cb(SimpleNamespace(client="operator"))
        h["led"].value = "red"
        h["led"].cb(SimpleNamespace(client="operator"))
        assert hw.tilt_deg == 15.0 and hw.led == LedState.RED
        h["tilt"].value = -20.0
        h["tilt"].cb(SimpleNamespace(client="observer"))  # read-only view: ignored
        assert hw.tilt_deg == 15.0
        panel.refresh()
        assert "pitch +15.3°" in h["md"].content and "Motor:** +15.0°" in h["md"].content
    finally:
        panel.close()
        src.close()


def test_readout_says_sensor_lost():
    assert "sensor lost" in format_readout(None, "sensor lost: unplugged", "Kinect: sensor lost")
