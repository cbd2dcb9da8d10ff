"""The frame model: camera intrinsics and one registered RGB-D frame (see docs/conventions.md)."""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kinect_io.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from kinect_io.body import GroundTruth


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of the (colour) image that depth is registered to.

    Defaults are the usual values for registered Kinect v1 data at 640x480
    (fx = fy = 525 px, principal point at the image centre), as used by the TUM RGB-D
    benchmark and PCL.
    """

    fx: float = 525.0
    fy: float = 525.0
    cx: float = 319.5
    cy: float = 239.5
    width: int = 640
    height: int = 480

    def __post_init__(self) -> None:
        for name in ("fx", "fy"):
            if not float(getattr(self, name)) > 0:
                raise InputError(f"intrinsics: {name} must be > 0, got {getattr(self, name)!r}")
        for name in ("width", "height"):
            if int(getattr(self, name)) <= 0:
                raise InputError(f"intrinsics: {name} must be a positive integer")

    @property
    def K(self) -> np.ndarray:
        """3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def backproject(self, u_px: np.ndarray, v_px: np.ndarray, z_m: np.ndarray) -> np.ndarray:
        """Pixel coordinates + depth (metres) -> (N, 3) points in the camera frame (metres)."""
        z = np.asarray(z_m, dtype=np.float64)
        x = (np.asarray(u_px, dtype=np.float64) - self.cx) * z / self.fx
        y = (np.asarray(v_px, dtype=np.float64) - self.cy) * z / self.fy
        return np.stack([x, y, z], axis=-1)

    def project(self, points_cam_m: np.ndarray) -> np.ndarray:
        """(N, 3) camera-frame points -> (N, 2) pixel coordinates (u, v)."""
        p = np.asarray(points_cam_m, dtype=np.float64)
        return np.stack([self.fx * p[..., 0] / p[..., 2] + self.cx,
                         self.fy * p[..., 1] / p[..., 2] + self.cy], axis=-1)

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, data: dict, *, origin: str = "intrinsics") -> "CameraIntrinsics":
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InputError(f"{origin}: unknown field(s) {', '.join(unknown)}; "
                             f"expected some of {', '.join(sorted(known))}")
        try:
            values = {k: (int(v) if k in ("width", "height") else float(v)) for k, v in data.items()}
        except (TypeError, ValueError) as exc:
            raise InputError(f"{origin}: every field must be a number ({exc})") from None
        try:
            return cls(**values)
        except InputError as exc:  # name the file, not just the field
            raise InputError(f"{origin}: {str(exc).removeprefix('intrinsics: ')}") from None

    @classmethod
    def from_file(cls, path: str | Path) -> "CameraIntrinsics":
        """Load intrinsics from a JSON or TOML file; missing fields keep the Kinect v1 defaults."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise InputError(f"{path}: cannot read intrinsics file ({exc.strerror})") from None
        try:
            if path.suffix.lower() == ".toml":
                data = tomllib.loads(text)
            else:
                data = json.loads(text)
        except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
            raise InputError(f"{path}: not valid {'TOML' if path.suffix.lower() == '.toml' else 'JSON'} ({exc})") from None
        if isinstance(data, dict) and "intrinsics" in data and isinstance(data["intrinsics"], dict):
            data = data["intrinsics"]
        if not isinstance(data, dict):
            raise InputError(f"{path}: expected a table/object of fx, fy, cx, cy, width, height")
        return cls.from_dict(data, origin=str(path))


KINECT_V1_INTRINSICS = CameraIntrinsics()


@dataclass(frozen=True, eq=False)
class RGBDFrame:
    """One registered colour + depth frame.

    Attributes:
        rgb: (H, W, 3) uint8, RGB order.
        depth_m: (H, W) float32 metres along the camera z axis, registered pixel-for-pixel
            to ``rgb``; 0 means no reading.
        t_s: timestamp in seconds on the source's own clock (TUM timestamps, device clock,
            synthetic scene time).
        index: frame index within the source (0-based, increasing).
        intrinsics: the colour camera's intrinsics.
        ground_truth: per-frame truth, only for synthetic frames (None otherwise).
    """

    rgb: np.ndarray
    depth_m: np.ndarray
    t_s: float
    index: int
    intrinsics: CameraIntrinsics = KINECT_V1_INTRINSICS
    ground_truth: "GroundTruth | None" = None

    def __post_init__(self) -> None:
        h, w = self.intrinsics.height, self.intrinsics.width
        if self.rgb.dtype != np.uint8 or self.rgb.shape != (h, w, 3):
            raise ValueError(f"rgb must be ({h}, {w}, 3) uint8, got {self.rgb.shape} {self.rgb.dtype}")
        if self.depth_m.dtype != np.float32 or self.depth_m.shape != (h, w):
            raise ValueError(f"depth_m must be ({h}, {w}) float32, got {self.depth_m.shape} {self.depth_m.dtype}")
        # Frames are shared between threads (pipeline, GUI, recorder): make them immutable.
        for arr in (self.rgb, self.depth_m):
            if arr.flags.writeable:
                arr.flags.writeable = False

    @property
    def shape(self) -> tuple[int, int]:
        return self.depth_m.shape  # type: ignore[return-value]

    @property
    def valid_depth(self) -> np.ndarray:
        """(H, W) bool: pixels with a depth reading."""
        return self.depth_m > 0
