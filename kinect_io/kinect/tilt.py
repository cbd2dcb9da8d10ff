"""Kinect v1 motor/accelerometer state: parse the device's replies, derive tilt (pure)."""

from __future__ import annotations

import enum
import math
import struct
from dataclasses import dataclass

#: accelerometer counts per g (KXSD9 datasheet, as used by libfreenect FREENECT_COUNTS_PER_G).
COUNTS_PER_G = 819.0
MAX_TILT_DEG = 31.0
MOTOR_STATE_BYTES = 10


class LedState(enum.IntEnum):
    """LED options (wValue of the 1414 LED request; libfreenect freenect_led_options)."""

    OFF = 0
    GREEN = 1
    RED = 2
    YELLOW = 3
    BLINK_GREEN = 4
    BLINK_RED_YELLOW = 6


class TiltStatus(enum.IntEnum):
    STOPPED = 0x00
    AT_LIMIT = 0x01
    MOVING = 0x04
    UNKNOWN = 0xFF


@dataclass(frozen=True)
class TiltState:
    """One accelerometer + motor reading.

    Attributes:
        accel_counts: raw (x, y, z), 819 counts per g, in the sensor's frame.
        motor_tilt_deg: the motor's own angle estimate (None when the device does not report it).
        status: motor status.
    """

    accel_counts: tuple[int, int, int]
    motor_tilt_deg: float | None
    status: TiltStatus

    @property
    def accel_g(self) -> tuple[float, float, float]:
        return tuple(c / COUNTS_PER_G for c in self.accel_counts)  # type: ignore[return-value]

    @property
    def pitch_deg(self) -> float:
        """Camera pitch from gravity (positive = looking up), libfreenect's x/y/z convention.

        At rest the accelerometer reads ~ +1 g on y; pitch is the rotation of gravity towards z.
        """
        x, y, z = self.accel_counts
        return math.degrees(math.atan2(z, math.hypot(x, y))) if (x or y or z) else float("nan")

    @property
    def roll_deg(self) -> float:
        """Camera roll from gravity (positive = rolled towards +x)."""
        x, y, _z = self.accel_counts
        return math.degrees(math.atan2(x, y)) if (x or y) else float("nan")

    def up_cam(self) -> tuple[float, float, float] | None:
        """Unit 'up' vector in the camera frame (x right, y down, z forward), or None at rest-less 0.

        The accelerometer measures the reaction to gravity: at rest it points up. Its y axis
        points up when the camera is level (counts +819 on y), the camera frame's y points down.
        """
        x, y, z = self.accel_counts
        n = math.sqrt(x * x + y * y + z * z)
        if n == 0:
            return None
        # Sensor axes -> camera axes: x same, y flipped (sensor y up vs camera y down), z same.
        return (x / n, -y / n, z / n)


def parse_motor_state(buf: bytes) -> TiltState:
    """The 10-byte reply to the 1414 motor's 0xC0/0x32 request.

    Bytes 2-7: big-endian int16 accelerometer x, y, z; byte 8: signed tilt in half degrees
    (0x80 = unknown); byte 9: status (libfreenect src/tilt.c).
    """
    if len(buf) != MOTOR_STATE_BYTES:
        raise ValueError(f"motor state must be {MOTOR_STATE_BYTES} bytes, got {len(buf)}")
    x, y, z, tilt_half_deg, status = struct.unpack_from(">hhhbB", buf, 2)
    tilt = None if tilt_half_deg == -128 else tilt_half_deg / 2.0
    try:
        st = TiltStatus(status)
    except ValueError:
        st = TiltStatus.UNKNOWN
    return TiltState((x, y, z), tilt, st)


def parse_audio_motor_state(reply: bytes) -> TiltState:
    """The reply to the 1473/K4W 'get state' command on the audio device.

    Skip 16 bytes, then little-endian int32 accelerometer x, y, z and tilt in whole degrees
    (libfreenect update_tilt_state_alt).
    """
    if len(reply) < 32:
        raise ValueError(f"audio-motor state reply must be >= 32 bytes, got {len(reply)}")
    x, y, z, tilt = struct.unpack_from("<4i", reply, 16)
    return TiltState((int(x), int(y), int(z)), float(tilt), TiltStatus.STOPPED)


def clamp_tilt_deg(deg: float) -> float:
    """Clamp a requested tilt to the motor's safe range (±31°)."""
    return max(-MAX_TILT_DEG, min(MAX_TILT_DEG, float(deg)))


def tilt_wvalue(deg: float) -> int:
    """wValue for the 1414 tilt request: int16(2·deg) as an unsigned 16-bit field."""
    return int(round(clamp_tilt_deg(deg) * 2)) & 0xFFFF


def make_motor_state(accel_counts: tuple[int, int, int], tilt_deg: float | None, status: int = 0) -> bytes:
    """Build a 1414 motor-state reply (for fakes and tests)."""
    half = -128 if tilt_deg is None else int(round(tilt_deg * 2))
    return b"\x00\x00" + struct.pack(">hhhbB", *accel_counts, half, status)
