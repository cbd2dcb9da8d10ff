"""Map USB errors to one-line DeviceNotAvailable messages that say what to do."""

from __future__ import annotations

import errno
import sys

from kinect_io.errors import DeviceNotAvailable

UDEV_HINT = ("install the udev rule: sudo cp kinect_io/udev/51-kinect.rules /etc/udev/rules.d/ && "
             "sudo udevadm control --reload && sudo udevadm trigger, add yourself to group 'plugdev' "
             "(sudo usermod -aG plugdev $USER, then log in again) and re-plug the Kinect")
BUSY_HINT = ("another program or the kernel's gspca_kinect driver holds it: close other Kinect programs, "
             "or unload the driver (sudo modprobe -r gspca_kinect; to keep it off: "
             "echo 'blacklist gspca_kinect' | sudo tee /etc/modprobe.d/blacklist-kinect.conf)")


def _errno_of(exc: BaseException) -> int | None:
    for attr in ("errno", "backend_error_code", "value"):
        code = getattr(exc, attr, None)
        if isinstance(code, int):
            return code
    return None


def classify(exc: BaseException) -> str:
    """'access', 'busy', 'gone' or 'other' for a pyusb/usb1/OS error."""
    code = _errno_of(exc)
    name = type(exc).__name__
    text = str(exc).lower()
    # pyusb reports errno values (libusb codes are mapped); usb1 uses negative libusb codes.
    if code in (errno.EACCES, errno.EPERM, -3) or "access" in name.lower() or "access denied" in text:
        return "access"
    if code in (errno.EBUSY, -6) or "busy" in name.lower() or "resource busy" in text:
        return "busy"
    if code in (errno.ENODEV, -4) or "nodevice" in name.lower() or "no such device" in text:
        return "gone"
    return "other"


def device_error(what: str, exc: BaseException) -> DeviceNotAvailable:
    """One clear line for a failure to open/claim ``what`` (e.g. 'Kinect camera 045e:02ae on bus 1')."""
    kind = classify(exc)
    if kind == "access":
        hint = UDEV_HINT if sys.platform.startswith("linux") else "run with permission to open USB devices"
        return DeviceNotAvailable(f"{what}: no permission to open it; {hint}")
    if kind == "busy":
        return DeviceNotAvailable(f"{what}: device is busy; {BUSY_HINT}")
    if kind == "gone":
        return DeviceNotAvailable(f"{what}: device disappeared (unplugged?); plug it back in")
    detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return DeviceNotAvailable(f"{what}: USB error ({detail})")
