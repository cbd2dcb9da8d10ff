"""Per-pixel body geometry of a crop (paper II-D-2, step 6): heights along up_cam and lateral positions, metres."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinect_io.frames import RGBDFrame
from woz_console.perception.types import Box


@dataclass(frozen=True, eq=False)
class BodyGeometry:
    """Per-pixel geometry of a crop: height along up_cam and lateral coordinate (metres).

    heights_m / lateral_m: (h, w) float32 for the crop at (y0, x0); NaN where there is no depth.
    lateral is along the horizontal direction closest to camera +x (image right).
    depth_m: the crop's depth, C-contiguous (flat indices into all three agree); None when
    built by hand (segment_trunks then takes it from the frame).
    """

    y0: int
    x0: int
    heights_m: np.ndarray
    lateral_m: np.ndarray
    depth_m: np.ndarray | None = None


_RAY_GRIDS: dict = {}  # (shape, intrinsics, up) -> full-frame (up . ray, lateral . ray) grids


def _ray_grids(shape: tuple[int, int], intr, up_cam: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) float32 up . ray and lateral . ray for pixel rays with z = 1, per frame size,
    intrinsics and up vector (the initialisation's: the same frame after frame, so kept)."""
    key = (shape, intr, tuple(float(v) for v in up_cam))
    grids = _RAY_GRIDS.get(key)
    if grids is None:
        up = np.asarray(up_cam, float)
        lat = np.array([1.0, 0.0, 0.0]) - up[0] * up
        lat /= np.linalg.norm(lat)
        ru = ((np.arange(0, shape[1], dtype=np.float32) - intr.cx) / intr.fx)[None, :]
        rv = ((np.arange(0, shape[0], dtype=np.float32) - intr.cy) / intr.fy)[:, None]
        # (formed in float64, then kept as float32: a height is then one float32 product, within
        # an ulp (~0.2 um at 2 m) of the float64 product rounded -- at the cost of one float32 pass)
        grids = ((up[0] * ru + up[1] * rv + up[2]).astype(np.float32),
                 (lat[0] * ru + lat[1] * rv + lat[2]).astype(np.float32))
        if len(_RAY_GRIDS) >= 4:
            _RAY_GRIDS.clear()
        _RAY_GRIDS[key] = grids
    return grids


def body_geometry(frame: RGBDFrame, box: Box, up_cam: tuple[float, float, float]) -> BodyGeometry:
    z = np.ascontiguousarray(frame.depth_m[box.y0:box.y1, box.x0:box.x1])
    up_ray, lat_ray = _ray_grids(frame.depth_m.shape, frame.intrinsics, up_cam)
    sl = (slice(box.y0, box.y1), slice(box.x0, box.x1))
    zz = np.where(z > 0, z, np.float32(np.nan)).astype(np.float32, copy=False)  # (one pass: NaN where no depth)
    heights = np.multiply(zz, up_ray[sl])
    lateral = np.multiply(zz, lat_ray[sl])
    return BodyGeometry(box.y0, box.x0, heights, lateral, z)
