"""The device panel in a real viser server and headless Chromium: the tilt field moves the motor."""

import socket
import time

import pytest

from browser_support import ARTIFACTS

pytestmark = pytest.mark.browser


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_tilt_and_readout_in_the_browser(browser):
    import viser

    from kinect_io.device import KinectSource, _fake_connector
    from kinect_io.usb import fake
    from woz_console.gui.device_panel import add_device_panel

    hw = fake.FakeKinectHardware(accel_counts=(0, 790, 216))
    src = KinectSource(_fake_connector(hw, realtime=True))
    port = _free_port()
    server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)
    panel = add_device_panel(server.gui, src)
    try:
        page = browser.new_page()
        try:
            page.goto(f"http://127.0.0.1:{server.get_port()}/")
            page.get_by_text("pitch +15.3°").wait_for(timeout=30000)  # accelerometer readout arrived
            tilt = page.locator("input[type=text][value='0']").first.element_handle()
            tilt.fill("12")
            tilt.press("Enter")
            deadline = time.monotonic() + 15
            while hw.tilt_deg != 12.0 and time.monotonic() < deadline:
                time.sleep(0.1)
            assert hw.tilt_deg == 12.0
            page.get_by_text("Motor: +12.0°").wait_for(timeout=15000)  # read back from the device
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "kinect_device_panel.png"))
        finally:
            page.close()
    finally:
        panel.close()
        src.close()
        server.stop()
