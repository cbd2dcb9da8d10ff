"""The shipped udev rule covers every Kinect v1 USB id the code opens."""

import re
from pathlib import Path

from kinect_io.usb import discovery

RULES = Path(__file__).resolve().parents[2] / "kinect_io" / "udev" / "51-kinect.rules"


def test_rule_lists_every_id_and_the_group_the_error_names():
    text = RULES.read_text()
    rules = [ln for ln in text.splitlines() if ln.startswith("SUBSYSTEM")]
    pids = {int(m, 16) for ln in rules for m in re.findall(r'idProduct}=="([0-9a-f]{4})"', ln)}
    wanted = {discovery.PID_CAMERA, discovery.PID_K4W_CAMERA, discovery.PID_MOTOR, discovery.PID_AUDIO,
              discovery.PID_1473_HUB_DEVICE, *discovery.PID_K4W_AUDIO}
    assert wanted <= pids
    assert all('ATTR{idVendor}=="045e"' in ln and 'GROUP="plugdev"' in ln for ln in rules)
    from kinect_io.usb.errors import UDEV_HINT
    assert "51-kinect.rules" in UDEV_HINT and "plugdev" in UDEV_HINT
