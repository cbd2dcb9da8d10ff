"""Pair depth and colour frames from the two streams and decode them into a registered RGBDFrame."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kinect_io.frames import CameraIntrinsics, RGBDFrame
from kinect_io.kinect.color import bayer_to_rgb
from kinect_io.kinect.depth import unpack_11bit
from kinect_io.kinect.packets import RawFrame
from kinect_io.registration import KINECT_V1_CALIBRATION, DepthCalibration, raw_to_meters, register_depth_to_color


@dataclass(frozen=True)
class RawPair:
    """A depth and a colour frame that belong together; ``t_s`` is the depth frame's arrival."""

    depth: RawFrame
    color: RawFrame
    t_s: float


@dataclass
class FramePairer:
    """Pair the newest depth and colour frames whose arrival times are within ``max_skew_s``.

    Both streams run at 30 Hz, so a partner is never more than half a period (16.7 ms) away
    while both flow; a frame whose partner was lost is replaced by the next one of its stream
    (never reused, never paired with a stale partner). Arrival times are the host's clock: the
    device's u32 timestamps share one camera clock, but its tick rate is undocumented and it
    restarts with every reconnect (see docs/kinect.md).
    """

    max_skew_s: float = 0.025
    pairs: int = 0
    unpaired: int = 0
    _depth: tuple[RawFrame, float] | None = field(default=None, repr=False)
    _color: tuple[RawFrame, float] | None = field(default=None, repr=False)

    def push(self, frame: RawFrame, t_s: float) -> RawPair | None:
        is_depth = frame.spec.name.startswith("depth")
        mine, other = ("_depth", "_color") if is_depth else ("_color", "_depth")
        partner = getattr(self, other)
        if partner is not None and abs(partner[1] - t_s) <= self.max_skew_s:
            setattr(self, other, None)
            self.pairs += 1
            if is_depth:
                return RawPair(frame, partner[0], t_s)
            return RawPair(partner[0], frame, partner[1])
        if getattr(self, mine) is not None:
            self.unpaired += 1
        setattr(self, mine, (frame, t_s))
        return None


@dataclass(frozen=True, eq=False)
class DecodedPair:
    """A pair in the device's own terms: demosaiced colour and raw (unregistered) disparity.

    What a raw recorder (fakenect dump) stores; ``to_rgbd`` turns it into a registered frame.
    """

    rgb: np.ndarray  # (H, W, 3) uint8 RGB
    raw_u16: np.ndarray  # (H, W) uint16 raw 11-bit disparity in depth-camera pixels, 2047 = none
    t_s: float
    depth_timestamp: int  # device u32 ticks
    color_timestamp: int
    packets_lost: int


def decode_pair(pair: RawPair, *, calibration: DepthCalibration = KINECT_V1_CALIBRATION,
                intrinsics: CameraIntrinsics | None = None) -> DecodedPair:
    """Unpack the 11-bit depth and demosaic the Bayer colour."""
    color_k = intrinsics or calibration.color
    raw = unpack_11bit(pair.depth.data, calibration.depth.width, calibration.depth.height)
    rgb = bayer_to_rgb(pair.color.data, color_k.width, color_k.height)
    return DecodedPair(rgb, raw, pair.t_s, pair.depth.timestamp, pair.color.timestamp,
                       pair.depth.packets_lost + pair.color.packets_lost)


def to_rgbd(decoded: DecodedPair, *, index: int, calibration: DepthCalibration = KINECT_V1_CALIBRATION,
            intrinsics: CameraIntrinsics | None = None) -> RGBDFrame:
    """Raw disparity -> metres (kinect_io.registration's model) registered to the colour image."""
    color_k = intrinsics or calibration.color
    depth_cam_m = raw_to_meters(decoded.raw_u16, calibration.disparity)
    depth_m = register_depth_to_color(depth_cam_m, calibration, color_k).astype(np.float32, copy=False)
    return RGBDFrame(rgb=decoded.rgb, depth_m=depth_m, t_s=decoded.t_s, index=index, intrinsics=color_k)


def decode_rgbd(pair: RawPair, *, index: int, calibration: DepthCalibration = KINECT_V1_CALIBRATION,
                intrinsics: CameraIntrinsics | None = None) -> RGBDFrame:
    """Unpack depth, demosaic colour, convert raw disparity to metres and register to colour.

    Args:
        intrinsics: the colour image's intrinsics (default ``calibration.color``); depth is
            registered to exactly these.
    """
    decoded = decode_pair(pair, calibration=calibration, intrinsics=intrinsics)
    return to_rgbd(decoded, index=index, calibration=calibration, intrinsics=intrinsics)
