"""Tilt motor, LED and accelerometer: 1414 motor device, or 1473/K4W over the audio device."""

from __future__ import annotations

import itertools
import struct
import threading
from typing import Protocol

from kinect_io.errors import DeviceNotAvailable
from kinect_io.kinect.tilt import (LedState, TiltState, parse_audio_motor_state, parse_motor_state,
                                   tilt_wvalue, clamp_tilt_deg, MOTOR_STATE_BYTES)
from kinect_io.usb import errors as usb_errors

# 1414 motor device 0x02B0: vendor control transfers (libfreenect src/tilt.c).
REQ_SET_LED = 0x06
REQ_SET_TILT = 0x31
REQ_GET_STATE = 0x32

# 1473 / K4W: 20-byte commands on the audio device's bulk OUT 0x01, replies on bulk IN 0x81.
AUDIO_CMD_MAGIC = 0x06022009
AUDIO_REPLY_MAGIC = 0x0A6FE000
AUDIO_CMD_LED = 0x10
AUDIO_CMD_TILT = 0x803B
AUDIO_CMD_STATE = 0x8032
AUDIO_LED = {LedState.OFF: 1, LedState.BLINK_GREEN: 2, LedState.GREEN: 3, LedState.RED: 4,
             LedState.YELLOW: 3, LedState.BLINK_RED_YELLOW: 3}


class MotorControl(Protocol):
    """What the device panel needs: tilt, LED, accelerometer."""

    def set_tilt_deg(self, deg: float) -> None: ...

    def set_led(self, led: LedState) -> None: ...

    def read_state(self) -> TiltState: ...

    def close(self) -> None: ...


class _Locked:
    # GUI callbacks run on a thread pool; USB handles are not safe for concurrent use.
    def __init__(self) -> None:
        self._lock = threading.Lock()


class Motor1414(_Locked):
    """The original Kinect's motor device (0x02B0), via pyusb control transfers."""

    def __init__(self, dev, timeout_ms: int = 500) -> None:
        super().__init__()
        self.dev = dev
        self.timeout_ms = timeout_ms

    def _call(self, what, fn, *args):
        import usb.core

        with self._lock:
            try:
                return fn(*args)
            except usb.core.USBError as exc:
                raise usb_errors.device_error(f"Kinect motor ({what})", exc) from None

    def set_tilt_deg(self, deg: float) -> None:
        self._call("tilt", self.dev.ctrl_transfer, 0x40, REQ_SET_TILT, tilt_wvalue(deg), 0, b"", self.timeout_ms)

    def set_led(self, led: LedState) -> None:
        self._call("LED", self.dev.ctrl_transfer, 0x40, REQ_SET_LED, int(LedState(led)), 0, b"", self.timeout_ms)

    def read_state(self) -> TiltState:
        buf = self._call("state", self.dev.ctrl_transfer, 0xC0, REQ_GET_STATE, 0, 0, MOTOR_STATE_BYTES, self.timeout_ms)
        return parse_motor_state(bytes(buf))

    def close(self) -> None:
        from kinect_io.usb.discovery import release

        release(self.dev)


class AudioMotor(_Locked):
    """1473 / K4W: motor, LED and accelerometer through the audio device's bulk endpoints.

    Works only once the audio firmware runs (the device then shows >= 2 interfaces; see
    kinect_io/usb/firmware.py).
    """

    def __init__(self, dev, timeout_ms: int = 250) -> None:
        super().__init__()
        self.dev = dev
        self.timeout_ms = timeout_ms
        self._tags = itertools.count()

    def _command(self, cmd: int, arg1: int, arg2: int | None, *, data_reply: int = 0) -> bytes:
        import usb.core

        tag = next(self._tags) & 0xFFFFFFFF
        packet = struct.pack("<4I", AUDIO_CMD_MAGIC, tag, arg1, cmd)
        if arg2 is not None:
            packet += struct.pack("<i", arg2)
        with self._lock:
            try:
                self.dev.write(0x01, packet, self.timeout_ms)
                data = bytes(self.dev.read(0x81, 512, self.timeout_ms)) if data_reply else b""
                status = bytes(self.dev.read(0x81, 512, self.timeout_ms))
            except usb.core.USBError as exc:
                raise usb_errors.device_error("Kinect motor over audio device", exc) from None
        if len(status) != 12:
            raise DeviceNotAvailable(f"Kinect motor over audio device: status reply of {len(status)} bytes (expected 12)")
        magic, _tag, code = struct.unpack("<3I", status)
        if magic != AUDIO_REPLY_MAGIC or code != 0:
            raise DeviceNotAvailable(f"Kinect motor over audio device: command 0x{cmd:x} failed "
                                     f"(magic 0x{magic:08x}, status {code})")
        return data

    def set_tilt_deg(self, deg: float) -> None:
        self._command(AUDIO_CMD_TILT, 0, int(round(clamp_tilt_deg(deg))))

    def set_led(self, led: LedState) -> None:
        self._command(AUDIO_CMD_LED, 0, AUDIO_LED[LedState(led)])

    def read_state(self) -> TiltState:
        # arg1 = 0x68: the number of bytes the device answers with.
        return parse_audio_motor_state(self._command(AUDIO_CMD_STATE, 0x68, None, data_reply=0x68))

    def close(self) -> None:
        from kinect_io.usb.discovery import release

        release(self.dev)
