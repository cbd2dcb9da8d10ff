"""Open one Kinect: find it, free the camera, read its calibration, start both streams."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any, Callable

from kinect_io.errors import DeviceNotAvailable
from kinect_io.kinect.calibration import DeviceRegistration
from kinect_io.kinect.tilt import LedState
from kinect_io.usb import discovery, firmware
from kinect_io.usb.camera import CameraCommander, CommandError
from kinect_io.usb.iso_stream import IsoConfig, IsoPacketSource, open_camera_usb1
from kinect_io.usb.motor import AudioMotor, Motor1414, MotorControl

log = logging.getLogger(__name__)


@dataclass
class KinectSession:
    """One opened, streaming Kinect. ``motor`` is None when tilt/LED are unavailable (see reason)."""

    model: discovery.KinectModel
    description: str
    iso: IsoPacketSource
    commander: CameraCommander
    camera_link: Any
    motor: MotorControl | None = None
    motor_unavailable: str | None = None
    registration: DeviceRegistration | None = None
    registration_error: str | None = None
    _closed: bool = field(default=False, repr=False)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for step in (self.commander.stop, self.iso.close, self.camera_link.close,
                     (self.motor.close if self.motor else (lambda: None))):
            try:
                step()
            except Exception as exc:  # noqa: BLE001 - a vanished device fails every step; carry on
                log.debug("Kinect teardown step failed: %s", exc)


def _usb1_camera_link(k: discovery.KinectUsb):
    return open_camera_usb1(k.bus, k.address, k4w=k.model is discovery.KinectModel.K4W, what=k.describe())


def _open_motor(k: discovery.KinectUsb, backend, firmware_path) -> tuple[MotorControl | None, str | None]:
    """The motor interface for this model, or (None, why not) — never fatal for streaming."""
    import usb.core

    try:
        if k.model is discovery.KinectModel.K1414:
            if k.motor is None:
                return None, "motor device 045e:02b0 not found next to the camera"
            return Motor1414(k.motor), None
        audio = k.audio
        if audio is None:
            return None, "audio device 045e:02ad not found (1473/K4W tilt goes through it)"
        if firmware.needs_firmware(audio):
            path = firmware.find_firmware(firmware_path)
            if path is None:
                return None, firmware.MISSING_HINT
            serial = audio.serial_number
            firmware.upload(audio, firmware.parse_firmware(path.read_bytes(), str(path)))
            discovery.release(audio)

            def audios():
                return [d.audio for d in discovery.find_kinects(backend) if d.audio is not None]

            audio = firmware.wait_for_reenumeration(audios, serial)
        return AudioMotor(audio), None
    except DeviceNotAvailable as exc:
        return None, str(exc)
    except usb.core.USBError as exc:
        return None, str(discovery.usb_errors.device_error("Kinect motor", exc))


def connect(selector: str = "", *, backend=None, firmware_path=None,
            camera_opener: Callable[[discovery.KinectUsb], Any] | None = None,
            iso_config: IsoConfig | None = None, read_registration: bool = True) -> KinectSession:
    """Find, open and start a Kinect; DeviceNotAvailable (one line) if it can't be used.

    Args:
        selector: '' for the first Kinect, or its index.
        backend: a pyusb backend (default: libusb via kinect_io.usb._libusb; tests pass a fake).
        camera_opener: opens the camera for commands + streaming (default: usb1, see iso_stream).
    """
    if backend is None:
        from kinect_io.usb._libusb import pyusb_backend

        backend = pyusb_backend()
    kinects = discovery.find_kinects(backend)
    if not kinects:
        raise DeviceNotAvailable(discovery.no_device_message(backend))
    k = discovery.select(kinects, selector)
    what = k.describe()
    # pyusb detaches gspca_kinect; the detach is kernel state and outlives this handle.
    discovery.detach_kernel_driver(k.camera, what)
    discovery.release(k.camera)
    link = (camera_opener or _usb1_camera_link)(k)
    try:
        commander = CameraCommander(link.control)
        registration = reg_error = None
        if read_registration:
            try:
                registration = commander.read_registration()
            except (CommandError, ValueError) as exc:
                reg_error = str(exc)  # streaming works without it; the default calibration is used
        iso = link.iso_source(iso_config)
        try:
            commander.start_depth()
            commander.start_video()
        except BaseException:
            iso.close()
            raise
    except DeviceNotAvailable:
        link.close()
        raise
    except Exception as exc:  # usb1 / pyusb errors from the command channel
        link.close()
        if type(exc).__module__.split(".")[0] not in ("usb", "usb1"):
            raise
        raise discovery.usb_errors.device_error(what, exc) from None
    motor, why = _open_motor(k, backend, firmware_path)
    if motor is not None and k.model.motor_via_audio:
        # libfreenect sets the LED of non-1414 devices at open "to keep the camera alive for
        # some systems which get freezes" (fnusb_keep_alive_led); best effort.
        try:
            motor.set_led(LedState.GREEN)
        except DeviceNotAvailable as exc:
            log.debug("Kinect keep-alive LED failed: %s", exc)
    return KinectSession(model=k.model, description=what, iso=iso, commander=commander, camera_link=link,
                         motor=motor, motor_unavailable=why, registration=registration,
                         registration_error=reg_error)
