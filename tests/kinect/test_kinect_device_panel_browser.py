"""The device panel in a real viser server and headless Chromium: the tilt field moves the motor."""

import shutil
import socket
import time
from pathlib import Path

import pytest

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts"

pytestmark = pytest.mark.browser


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.skipif(not Path(CHROMIUM).exists() or shutil.which("chromium") is None, reason="needs Debian chromium")
def test_tilt_and_readout_in_the_browser():
    sync_api = pytest.importorskip("playwright.sync_api")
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
        with sync_api.sync_playwright() as p:
            # a fresh profile per run (playwright's own temporary user-data-dir)
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": 1200, "height": 700})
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
            browser.close()
    finally:
        panel.close()
        src.close()
        server.stop()
