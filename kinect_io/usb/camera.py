"""The camera's command channel ('GM' requests, 'RB' replies) and the register writes that stream."""

from __future__ import annotations

import struct
import time
from dataclasses import dataclass
from typing import Protocol

from kinect_io.errors import DeviceNotAvailable
from kinect_io.kinect import calibration as cal

# Command header (libfreenect src/flags.c send_cmd; OpenKinect protocol notes):
# magic 'GM' (request) / 'RB' (reply), u16 length in 16-bit words of the payload, u16 opcode,
# u16 tag (increments per command). Requests go out as vendor control transfers 0x40/0 and
# replies are polled with 0xC0/0 until the camera has one (length neither 0 nor 0x200).
_CMD_HEADER = struct.Struct("<2sHHH")
REQUEST_MAGIC = b"GM"
REPLY_MAGIC = b"RB"
REPLY_POLL_LENGTH = 0x200

OPCODE_READ_REGISTER = 0x02
OPCODE_WRITE_REGISTER = 0x03
OPCODE_GET_FIXED_PARAMS = 0x04
OPCODE_ALGORITHM_PARAMS = 0x16

# Registers (libfreenect src/cameras.c freenect_start_depth / freenect_start_video).
REG_PROJECTOR_CYCLE = 0x105
REG_DEPTH_STREAM = 0x06  # 0 stop, 2 start
REG_DEPTH_FORMAT = 0x12  # 3 = 11-bit packed
REG_DEPTH_RESOLUTION = 0x13  # 1 = 640x480
REG_DEPTH_FPS = 0x14  # 0x1e = 30 Hz
REG_DEPTH_HFLIP = 0x17
REG_VIDEO_STREAM = 0x05  # 0 stop, 1 start (colour)
REG_VIDEO_FORMAT = 0x0C  # 0 = Bayer
REG_VIDEO_RESOLUTION = 0x0D  # 1 = 640x480
REG_VIDEO_FPS = 0x0E  # 0x1e = 30 Hz
REG_VIDEO_HFLIP = 0x47

START_DEPTH_11BIT_640_30 = (
    (REG_PROJECTOR_CYCLE, 0x00), (REG_DEPTH_STREAM, 0x00), (REG_DEPTH_FORMAT, 0x03),
    (REG_DEPTH_RESOLUTION, 0x01), (REG_DEPTH_FPS, 0x1E), (REG_DEPTH_STREAM, 0x02), (REG_DEPTH_HFLIP, 0x00),
)
START_BAYER_640_30 = (
    (REG_VIDEO_FORMAT, 0x00), (REG_VIDEO_RESOLUTION, 0x01), (REG_VIDEO_FPS, 0x1E),
    (REG_VIDEO_STREAM, 0x01), (REG_VIDEO_HFLIP, 0x00),
)
STOP_DEPTH = ((REG_DEPTH_STREAM, 0x00),)
STOP_VIDEO = ((REG_VIDEO_STREAM, 0x00),)

RESOLUTION_MEDIUM = 1  # libfreenect FREENECT_RESOLUTION_MEDIUM (640x480)
FPS_30 = 30
PARAM_CONST_SHIFT, PARAM_REGISTRATION, PARAM_PAD_INFO = 0x00, 0x40, 0x41


class ControlChannel(Protocol):
    """Vendor control transfers on the camera's endpoint 0 (pyusb Device or a usb1 adapter)."""

    def control_out(self, request_type: int, request: int, value: int, index: int, data: bytes,
                    timeout_ms: int) -> int: ...

    def control_in(self, request_type: int, request: int, value: int, index: int, length: int,
                   timeout_ms: int) -> bytes: ...


class PyusbControl:
    """ControlChannel over a pyusb Device."""

    def __init__(self, dev) -> None:
        self.dev = dev

    def control_out(self, request_type, request, value, index, data, timeout_ms):
        return self.dev.ctrl_transfer(request_type, request, value, index, bytes(data), timeout_ms)

    def control_in(self, request_type, request, value, index, length, timeout_ms):
        return bytes(self.dev.ctrl_transfer(request_type, request, value, index, length, timeout_ms))


class CommandError(DeviceNotAvailable):
    """The camera did not answer a command as the protocol says it should."""


@dataclass
class CameraCommander:
    """Sends commands to the camera and checks the replies (magic, opcode, tag, length)."""

    channel: ControlChannel
    timeout_ms: int = 500
    reply_timeout_s: float = 1.0
    tag: int = 0

    def send(self, opcode: int, payload: bytes = b"") -> bytes:
        """One command; returns the reply payload (after its 8-byte header)."""
        if len(payload) % 2:
            raise ValueError("command payload must be a whole number of 16-bit words")
        tag = self.tag & 0xFFFF
        request = _CMD_HEADER.pack(REQUEST_MAGIC, len(payload) // 2, opcode, tag) + payload
        self.channel.control_out(0x40, 0, 0, 0, request, self.timeout_ms)
        deadline = time.monotonic() + self.reply_timeout_s
        while True:
            reply = self.channel.control_in(0xC0, 0, 0, 0, REPLY_POLL_LENGTH, self.timeout_ms)
            if len(reply) not in (0, REPLY_POLL_LENGTH):
                break
            if time.monotonic() > deadline:
                raise CommandError(f"Kinect camera: no reply to command 0x{opcode:02x} within "
                                   f"{self.reply_timeout_s:.1f} s; re-plug the Kinect")
            time.sleep(0.0005)
        if len(reply) < _CMD_HEADER.size:
            raise CommandError(f"Kinect camera: reply to 0x{opcode:02x} is only {len(reply)} bytes")
        magic, words, r_opcode, r_tag = _CMD_HEADER.unpack_from(reply)
        body = reply[_CMD_HEADER.size:]
        problems = []
        if magic != REPLY_MAGIC:
            problems.append(f"magic {magic!r}")
        if r_opcode != opcode:
            problems.append(f"opcode 0x{r_opcode:02x}")
        if r_tag != tag:
            problems.append(f"tag {r_tag}")
        if words * 2 != len(body):
            problems.append(f"length {words} words for {len(body)} bytes")
        if problems:
            raise CommandError(f"Kinect camera: bad reply to command 0x{opcode:02x} ({', '.join(problems)})")
        self.tag = (self.tag + 1) & 0xFFFF
        return bytes(body)

    def write_register(self, reg: int, value: int) -> None:
        self.send(OPCODE_WRITE_REGISTER, struct.pack("<HH", reg, value))

    def read_register(self, reg: int) -> int:
        body = self.send(OPCODE_READ_REGISTER, struct.pack("<H", reg))
        if len(body) < 4:
            raise CommandError(f"Kinect camera: register 0x{reg:04x} read returned {len(body)} bytes")
        return struct.unpack_from("<HH", body)[1]

    def write_registers(self, writes) -> None:
        for reg, value in writes:
            self.write_register(reg, value)

    def start_depth(self) -> None:
        """11-bit packed depth, 640x480, 30 Hz."""
        self.write_registers(START_DEPTH_11BIT_640_30)

    def start_video(self) -> None:
        """Bayer colour, 640x480, 30 Hz."""
        self.write_registers(START_BAYER_640_30)

    def stop(self) -> None:
        self.write_registers(STOP_DEPTH + STOP_VIDEO)

    def _algorithm_param(self, param: int) -> bytes:
        return self.send(OPCODE_ALGORITHM_PARAMS, struct.pack("<5H", param, 0, RESOLUTION_MEDIUM, FPS_30, 0))

    def read_registration(self) -> cal.DeviceRegistration:
        """The camera's registration parameters (what libfreenect reads at init)."""
        start, end, crop = cal.parse_pad_info(self._algorithm_param(PARAM_PAD_INFO))
        zero_plane = cal.parse_zero_plane(self.send(OPCODE_GET_FIXED_PARAMS, bytes(10)))
        reg_info = cal.parse_reg_info(self._algorithm_param(PARAM_REGISTRATION))
        const_shift = cal.parse_const_shift(self._algorithm_param(PARAM_CONST_SHIFT))
        return cal.DeviceRegistration(reg_info, start, end, crop, zero_plane, const_shift)
