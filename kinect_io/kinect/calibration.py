"""Parse the registration parameters a Kinect v1 camera reports (pure, bytes in)."""

from __future__ import annotations

import struct
from dataclasses import dataclass

# Reply layouts from libfreenect src/cameras.c (freenect_fetch_*) and
# include/libfreenect_registration.h. All little-endian.
REG_INFO_FIELDS = (
    "dx_center", "ax", "bx", "cx", "dx", "dx_start", "ay", "by", "cy", "dy", "dy_start",
    "dx_beta_start", "dy_beta_start", "rollout_blank", "rollout_size", "dx_beta_inc", "dy_beta_inc",
    "dxdx_start", "dxdy_start", "dydx_start", "dydy_start", "dxdxdx_start", "dydxdx_start",
    "dxdxdy_start", "dydxdy_start", "back_comp1", "dydydx_start", "back_comp2", "dydydy_start",
)
REG_INFO_REPLY_BYTES = 2 + 4 * len(REG_INFO_FIELDS)  # 118
PAD_INFO_REPLY_BYTES = 8
CONST_SHIFT_REPLY_BYTES = 4
ZERO_PLANE_OFFSET = 94  # the four floats sit at this offset of the fixed-params reply
ZERO_PLANE_REPLY_BYTES = {"1414": 322, "other": 334}


@dataclass(frozen=True)
class ZeroPlaneInfo:
    """Geometry of the IR projector/camera pair, as the camera reports it."""

    dcmos_emitter_dist_cm: float  # IR camera to IR emitter
    dcmos_rcmos_dist_cm: float  # IR camera to RGB camera
    reference_distance_mm: float  # the IR camera's focal length
    reference_pixel_size_mm: float  # one pixel on the zero plane


@dataclass(frozen=True)
class DeviceRegistration:
    """Everything the camera reports for depth -> colour registration (documented in docs/kinect.md)."""

    reg_info: dict[str, int]
    start_lines: int
    end_lines: int
    cropping_lines: int
    zero_plane: ZeroPlaneInfo
    const_shift: float

    def to_dict(self) -> dict:
        return {"reg_info": dict(self.reg_info), "pad_info": {"start_lines": self.start_lines,
                "end_lines": self.end_lines, "cropping_lines": self.cropping_lines},
                "zero_plane": self.zero_plane.__dict__.copy(), "const_shift": self.const_shift}


def _need(name: str, reply: bytes, n: int) -> None:
    if len(reply) < n:
        raise ValueError(f"{name}: reply has {len(reply)} bytes, expected {n}")


def parse_reg_info(reply: bytes) -> dict[str, int]:
    _need("registration info", reply, REG_INFO_REPLY_BYTES)
    values = struct.unpack_from(f"<{len(REG_INFO_FIELDS)}i", reply, 2)
    return dict(zip(REG_INFO_FIELDS, values))


def parse_pad_info(reply: bytes) -> tuple[int, int, int]:
    _need("registration pad info", reply, PAD_INFO_REPLY_BYTES)
    return struct.unpack_from("<3H", reply, 2)


def parse_const_shift(reply: bytes) -> float:
    _need("constant shift", reply, CONST_SHIFT_REPLY_BYTES)
    return float(struct.unpack_from("<H", reply, 2)[0])


def parse_zero_plane(reply: bytes) -> ZeroPlaneInfo:
    _need("zero plane info", reply, ZERO_PLANE_OFFSET + 16)
    e, r, d, p = struct.unpack_from("<4f", reply, ZERO_PLANE_OFFSET)
    return ZeroPlaneInfo(e, r, d, p)
