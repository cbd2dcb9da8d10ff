"""Find Kinect v1 sensors on USB (pyusb): camera, motor and audio devices, and the model."""

from __future__ import annotations

import enum
import sys
from dataclasses import dataclass, field
from typing import Any

from kinect_io.errors import DeviceNotAvailable
from kinect_io.usb import errors as usb_errors

# USB ids (libfreenect src/freenect_internal.h; OpenKinect protocol notes).
VID_MICROSOFT = 0x045E
PID_CAMERA = 0x02AE
PID_K4W_CAMERA = 0x02BF
PID_MOTOR = 0x02B0  # model 1414 only
PID_AUDIO = 0x02AD
PID_1473_HUB_DEVICE = 0x02C2  # model 1473 has this in place of the motor
PID_K4W_AUDIO = (0x02BE, 0x02C3, 0x02BB)  # as shipped / latest SDK firmware / beta SDK firmware
PID_KINECT_V2 = 0x02D9
BCD_DEVICE_1414 = 0x010B  # the camera's bcdDevice on the original Xbox 360 Kinect


class KinectModel(enum.Enum):
    """Which Kinect v1: they differ in how tilt, LED and accelerometer are reached."""

    K1414 = "1414"  # Xbox 360, motor device 0x02B0
    K1473 = "1473"  # Xbox 360 (later), motor over the audio device after firmware upload
    K4W = "k4w"  # Kinect for Windows, camera 0x02BF (interface 0 alt setting 1)

    @property
    def motor_via_audio(self) -> bool:
        return self is not KinectModel.K1414


def model_of_camera(id_product: int, bcd_device: int) -> KinectModel:
    """The model from the camera's descriptor (libfreenect fnusb_open_subdevices)."""
    if id_product == PID_K4W_CAMERA:
        return KinectModel.K4W
    return KinectModel.K1414 if bcd_device == BCD_DEVICE_1414 else KinectModel.K1473


@dataclass
class KinectUsb:
    """One Kinect's USB devices (pyusb Device objects; motor/audio may be absent)."""

    camera: Any
    model: KinectModel
    motor: Any = None
    audio: Any = None
    extra: list = field(default_factory=list)

    @property
    def bus(self) -> int | None:
        return getattr(self.camera, "bus", None)

    @property
    def address(self) -> int | None:
        return getattr(self.camera, "address", None)

    def describe(self) -> str:
        return (f"Kinect {self.model.value} camera {VID_MICROSOFT:04x}:{self.camera.idProduct:04x} "
                f"on bus {self.bus} address {self.address}")


def _parent_key(dev: Any):
    # Devices of one Kinect hang off its internal hub: same bus, same parent port path.
    ports = getattr(dev, "port_numbers", None)
    return (getattr(dev, "bus", None), tuple(ports[:-1]) if ports else None)


def _sibling(camera: Any, candidates: list) -> Any:
    """The candidate on the camera's own hub, else the only one on its bus, else the only one."""
    if not candidates:
        return None
    key = _parent_key(camera)
    same_parent = [d for d in candidates if key[1] is not None and _parent_key(d) == key]
    if same_parent:
        return same_parent[0]
    same_bus = [d for d in candidates if getattr(d, "bus", None) == key[0]]
    if len(same_bus) == 1:
        return same_bus[0]
    return candidates[0] if len(candidates) == 1 else None


def find_kinects(backend: Any = None) -> list[KinectUsb]:
    """Every Kinect v1 camera on USB with its motor/audio siblings (pyusb; no device is opened)."""
    import usb.core

    from kinect_io.usb._libusb import pyusb_backend

    backend = backend or pyusb_backend()
    try:
        devices = list(usb.core.find(find_all=True, idVendor=VID_MICROSOFT, backend=backend))
    except usb.core.NoBackendError:  # pragma: no cover - pyusb_backend() raised already
        raise DeviceNotAvailable("no libusb backend for pyusb; install libusb-package") from None
    except usb.core.USBError as exc:
        raise usb_errors.device_error("USB bus enumeration", exc) from None
    cameras = [d for d in devices if d.idProduct in (PID_CAMERA, PID_K4W_CAMERA)]
    motors = [d for d in devices if d.idProduct == PID_MOTOR]
    audios = [d for d in devices if d.idProduct == PID_AUDIO or d.idProduct in PID_K4W_AUDIO]
    found = []
    for cam in cameras:
        model = model_of_camera(cam.idProduct, cam.bcdDevice)
        found.append(KinectUsb(camera=cam, model=model,
                               motor=_sibling(cam, motors) if model is KinectModel.K1414 else None,
                               audio=_sibling(cam, audios)))
    return found


def no_device_message(backend: Any = None) -> str:
    """The one line to show when no Kinect v1 camera is on the bus (mentions a v2 if present)."""
    msg = ("no Kinect v1 found on USB (looked for camera 045e:02ae / 045e:02bf); plug in the Kinect "
           "and its power adapter (the USB plug alone does not power it), then check `lsusb`")
    try:
        import usb.core

        from kinect_io.usb._libusb import pyusb_backend

        if usb.core.find(idVendor=VID_MICROSOFT, idProduct=PID_KINECT_V2, backend=backend or pyusb_backend()):
            msg = "found a Kinect v2 (045e:02d9), which speaks a different protocol; this needs a Kinect v1"
    except Exception:  # noqa: BLE001 - the message is best effort, the caller raises anyway
        pass
    return msg


def select(kinects: list[KinectUsb], serial_or_index: str = "") -> KinectUsb:
    """Pick a Kinect by index ('0', '1', ...) or empty for the first."""
    if not kinects:
        raise DeviceNotAvailable(no_device_message())
    if not serial_or_index:
        return kinects[0]
    try:
        i = int(serial_or_index)
    except ValueError:
        raise DeviceNotAvailable(f"kinect:{serial_or_index}: expected a device index 0..{len(kinects) - 1}") from None
    if not 0 <= i < len(kinects):
        raise DeviceNotAvailable(f"kinect:{i}: only {len(kinects)} Kinect(s) attached (index 0..{len(kinects) - 1})")
    return kinects[i]


def detach_kernel_driver(dev: Any, what: str, interface: int = 0) -> bool:
    """Detach the kernel's driver (gspca_kinect on the camera) from ``interface``; True if it did.

    The detach is kernel state, not tied to this handle: it lasts until the driver is re-bound,
    so the streaming handle opened afterwards (usb1) finds the interface free.
    """
    import usb.core

    if not sys.platform.startswith("linux"):
        return False
    try:
        if dev.is_kernel_driver_active(interface):
            dev.detach_kernel_driver(interface)
            return True
    except NotImplementedError:  # backend without driver control
        return False
    except usb.core.USBError as exc:
        raise usb_errors.device_error(what, exc) from None
    return False


def release(dev: Any) -> None:
    """Close pyusb's handle on ``dev`` (ignore errors: the device may be gone)."""
    try:
        import usb.util

        usb.util.dispose_resources(dev)
    except Exception:  # noqa: BLE001 - best effort during teardown
        pass
