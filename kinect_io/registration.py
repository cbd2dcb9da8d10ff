"""Kinect v1 depth model: raw 11-bit disparity <-> metres, and registration of depth to colour.

Disparity model (``DisparityModel``): ``z_m = 1 / (a * raw + b)`` with a = -0.0030711016,
b = 3.3309495161 — the fit by Stéphane Magnenat / Nicolas Burrus published on the OpenKinect
wiki ("Imaging Information") and N. Burrus, "Kinect calibration"
(http://nicolas.burrus.name/index.php/Research/KinectCalibration), also used by M. Fisher's
Kinect notes and many ROS/Processing ports. It is exactly invertible
(``raw = (1/z - b) / a``), which the writers and fake devices need. raw 2047 means "no
reading"; raws at or beyond the model's pole (~1084) and depths outside
[min_depth_m, max_depth_m] are treated as no reading too (0 m).

Registration (``DepthCalibration``): the IR (depth) camera and the colour camera are ~2.5 cm
apart, so an unregistered depth image is re-projected into the colour camera:
``p_depth = backproject(u_d, v_d, z)``, ``p_color = R_color_depth @ p_depth + t_color_depth_m``,
``(u_c, v_c) = project_color(p_color)``, keeping the NEAREST point where several land on one
colour pixel (a z-buffer), and leaving 0 where none land (disocclusion shadows; small holes).
The defaults are Burrus's published Kinect v1 calibration (same page as above); lens
distortion is ignored (its effect is < 1 px over most of the image at these coefficients).
A per-device calibration can be loaded from JSON/TOML with ``DepthCalibration.from_file``.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from kinect_io.errors import InputError
from kinect_io.frames import CameraIntrinsics


@dataclass(frozen=True)
class DisparityModel:
    """raw 11-bit Kinect v1 disparity <-> metres: ``z = 1 / (a*raw + b)`` (see module docstring)."""

    a: float = -0.0030711016
    b: float = 3.3309495161
    #: the device's "no reading" code
    no_reading_raw: int = 2047
    #: the sensor's usable range; outside it a conversion gives 0 (no reading)
    min_depth_m: float = 0.3
    max_depth_m: float = 10.0

    def step_m(self, depth_m: np.ndarray | float) -> np.ndarray | float:
        """Depth quantisation step at ``depth_m``: dz/draw = |a| z² (metres per raw unit)."""
        return abs(self.a) * np.asarray(depth_m, dtype=np.float64) ** 2


KINECT_V1_DISPARITY = DisparityModel()


def raw_to_meters(raw_u16: np.ndarray, model: DisparityModel = KINECT_V1_DISPARITY) -> np.ndarray:
    """Raw 11-bit disparity (any shape, integer) -> depth in metres (float32, 0 = no reading)."""
    raw = np.asarray(raw_u16)
    # A lookup table over all 2048 codes is exact and ~10x faster than the division per pixel.
    codes = np.arange(2048, dtype=np.float64)
    denom = model.a * codes + model.b
    with np.errstate(divide="ignore"):
        lut = np.where(denom > 0, 1.0 / np.where(denom > 0, denom, 1.0), 0.0)
    lut[(lut < model.min_depth_m) | (lut > model.max_depth_m)] = 0.0
    lut[model.no_reading_raw] = 0.0
    lut = lut.astype(np.float32)
    # Values above 11 bits are not Kinect disparities: no reading, never a wrapped value.
    idx = np.clip(raw.astype(np.int64, copy=False), 0, 2047)
    out = lut[idx]
    out[raw.astype(np.int64, copy=False) > 2047] = 0.0
    return out


def meters_to_raw(depth_m: np.ndarray, model: DisparityModel = KINECT_V1_DISPARITY) -> np.ndarray:
    """Depth in metres (any shape; 0/NaN/out-of-range = no reading) -> raw disparity uint16.

    Rounds to the nearest code, so ``raw_to_meters(meters_to_raw(z))`` is within half a
    disparity step (``model.step_m(z) / 2``, to first order) of z inside the sensor's range.
    """
    z = np.asarray(depth_m, dtype=np.float64)
    valid = np.isfinite(z) & (z >= model.min_depth_m) & (z <= model.max_depth_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        raw = np.rint((1.0 / np.where(valid, z, 1.0) - model.b) / model.a)
    raw = np.clip(raw, 0, model.no_reading_raw - 1)
    out = np.where(valid, raw, model.no_reading_raw).astype(np.uint16)
    # Rounding at the range ends can step just outside it; those codes decode to 0, so
    # mark them honestly as no reading.
    back = raw_to_meters(out, model)
    out[valid & (back == 0)] = model.no_reading_raw
    return out


# Burrus's Kinect v1 calibration (see module docstring). R and t map depth-camera
# coordinates to colour-camera coordinates: p_color = R p_depth + t (metres).
_BURRUS_DEPTH = CameraIntrinsics(fx=5.9421434211923247e02, fy=5.9104053696870778e02,
                                 cx=3.3930780975300314e02, cy=2.4273913761751615e02,
                                 width=640, height=480)
_BURRUS_COLOR = CameraIntrinsics(fx=5.2921508098293293e02, fy=5.2556393630057437e02,
                                 cx=3.2894272028759258e02, cy=2.6748068171871557e02,
                                 width=640, height=480)
_BURRUS_R = ((9.9984628826577793e-01, 1.2635359098409581e-03, -1.7487233004436643e-02),
             (-1.4779096108364480e-03, 9.9992385683542895e-01, -1.2251380107679535e-02),
             (1.7470421412464927e-02, 1.2275341476520762e-02, 9.9977202419716948e-01))
_BURRUS_T = (1.9985242312092553e-02, -7.4423738761617583e-04, -1.0916736334336222e-02)


def _tuple3x3(value: object, origin: str) -> tuple[tuple[float, ...], ...]:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{origin}: R_color_depth must be a 3x3 array of numbers") from None
    if arr.shape == (9,):
        arr = arr.reshape(3, 3)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise InputError(f"{origin}: R_color_depth must be a 3x3 array of finite numbers, got shape {arr.shape}")
    if not np.allclose(arr @ arr.T, np.eye(3), atol=1e-3) or np.linalg.det(arr) <= 0:
        raise InputError(f"{origin}: R_color_depth is not a rotation matrix (R Rᵀ ≠ I or det ≤ 0)")
    return tuple(tuple(float(x) for x in row) for row in arr)


def _tuple3(value: object, origin: str) -> tuple[float, float, float]:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{origin}: t_color_depth_m must be 3 numbers (metres)") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{origin}: t_color_depth_m must be 3 finite numbers (metres)")
    if np.linalg.norm(arr) > 0.5:
        raise InputError(f"{origin}: t_color_depth_m = {arr.tolist()} is over 0.5 m — "
                         "it is in metres (Kinect v1's cameras are ~2.5 cm apart)")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class DepthCalibration:
    """Depth (IR) camera intrinsics and its pose in the colour camera (defaults: Kinect v1, Burrus).

    Attributes:
        depth: intrinsics of the unregistered depth image.
        color: intrinsics of the device's colour image (used when no other colour intrinsics
            are given to ``register_depth_to_color``).
        R_color_depth: 3x3 rotation, depth-camera -> colour-camera coordinates.
        t_color_depth_m: translation (metres), ``p_color = R p_depth + t``.
        disparity: the raw -> metres model for this device.
    """

    depth: CameraIntrinsics = _BURRUS_DEPTH
    color: CameraIntrinsics = _BURRUS_COLOR
    R_color_depth: tuple[tuple[float, ...], ...] = _BURRUS_R
    t_color_depth_m: tuple[float, float, float] = _BURRUS_T
    disparity: DisparityModel = field(default_factory=DisparityModel)

    def __post_init__(self) -> None:
        object.__setattr__(self, "R_color_depth", _tuple3x3(self.R_color_depth, "calibration"))
        object.__setattr__(self, "t_color_depth_m", _tuple3(self.t_color_depth_m, "calibration"))

    @property
    def R(self) -> np.ndarray:
        return np.asarray(self.R_color_depth, dtype=np.float64)

    @property
    def t_m(self) -> np.ndarray:
        return np.asarray(self.t_color_depth_m, dtype=np.float64)

    def to_dict(self) -> dict:
        return {
            "depth_intrinsics": self.depth.to_dict(),
            "color_intrinsics": self.color.to_dict(),
            "R_color_depth": [list(row) for row in self.R_color_depth],
            "t_color_depth_m": list(self.t_color_depth_m),
            "disparity": {"a": self.disparity.a, "b": self.disparity.b,
                          "no_reading_raw": self.disparity.no_reading_raw,
                          "min_depth_m": self.disparity.min_depth_m,
                          "max_depth_m": self.disparity.max_depth_m},
        }

    @classmethod
    def from_dict(cls, data: dict, *, origin: str = "calibration") -> "DepthCalibration":
        """Build from a dict; every key is optional (missing ones keep the Kinect v1 defaults)."""
        known = {"depth_intrinsics", "color_intrinsics", "R_color_depth", "t_color_depth_m", "disparity"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InputError(f"{origin}: unknown field(s) {', '.join(unknown)}; expected some of "
                             f"{', '.join(sorted(known))}")
        kwargs: dict = {}
        for key, attr in (("depth_intrinsics", "depth"), ("color_intrinsics", "color")):
            if key in data:
                if not isinstance(data[key], dict):
                    raise InputError(f"{origin}: {key} must be a table of fx, fy, cx, cy, width, height")
                try:
                    kwargs[attr] = CameraIntrinsics.from_dict(data[key], origin=f"{origin}: {key}")
                except InputError as exc:
                    msg = str(exc)
                    raise InputError(msg if msg.startswith(origin) else f"{origin}: {key}: {msg}") from None
        if "R_color_depth" in data:
            kwargs["R_color_depth"] = _tuple3x3(data["R_color_depth"], origin)
        if "t_color_depth_m" in data:
            kwargs["t_color_depth_m"] = _tuple3(data["t_color_depth_m"], origin)
        if "disparity" in data:
            d = data["disparity"]
            names = {"a", "b", "no_reading_raw", "min_depth_m", "max_depth_m"}
            if not isinstance(d, dict) or set(d) - names:
                raise InputError(f"{origin}: disparity must be a table with some of {', '.join(sorted(names))}")
            try:
                vals = {k: (int(v) if k == "no_reading_raw" else float(v)) for k, v in d.items()}
            except (TypeError, ValueError):
                raise InputError(f"{origin}: disparity fields must be numbers") from None
            model = DisparityModel(**vals)
            if model.a >= 0 or not 0 < model.min_depth_m < model.max_depth_m:
                raise InputError(f"{origin}: disparity needs a < 0 and 0 < min_depth_m < max_depth_m")
            kwargs["disparity"] = model
        return cls(**kwargs)

    @classmethod
    def from_file(cls, path: str | Path) -> "DepthCalibration":
        """Load from a JSON or TOML file with the keys of ``to_dict`` (all optional)."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise InputError(f"{path}: cannot read calibration file ({exc.strerror})") from None
        is_toml = path.suffix.lower() == ".toml"
        try:
            data = tomllib.loads(text) if is_toml else json.loads(text)
        except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
            raise InputError(f"{path}: not valid {'TOML' if is_toml else 'JSON'} ({exc})") from None
        if not isinstance(data, dict):
            raise InputError(f"{path}: expected a table/object with depth_intrinsics, R_color_depth, ...")
        return cls.from_dict(data, origin=str(path))

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=2) + "\n")


KINECT_V1_CALIBRATION = DepthCalibration()


@lru_cache(maxsize=8)
def _rotated_rays(src: CameraIntrinsics, R_key: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """R @ ((u-cx)/fx, (v-cy)/fy, 1) for every src pixel, as three float32 images (cached)."""
    R = np.asarray(R_key, dtype=np.float64)
    u, v = np.meshgrid(np.arange(src.width), np.arange(src.height))
    rays = np.stack([(u - src.cx) / src.fx, (v - src.cy) / src.fy, np.ones(u.shape)], axis=-1)
    rot = rays @ R.T
    return tuple(np.ascontiguousarray(rot[..., i], dtype=np.float32) for i in range(3))  # type: ignore[return-value]


def reproject_depth(depth_m: np.ndarray, src: CameraIntrinsics, dst: CameraIntrinsics,
                    R_dst_src: np.ndarray, t_dst_src_m: np.ndarray, *,
                    fill_gaps: bool = True) -> np.ndarray:
    """Re-project a depth image from camera ``src`` into camera ``dst`` (z-buffered).

    Args:
        depth_m: (src.height, src.width) depth in metres along src's z axis, 0 = no reading.
        R_dst_src, t_dst_src_m: p_dst = R p_src + t (metres).
        fill_gaps: where dst magnifies src (larger focal length), fill the one-pixel gaps
            this leaves (a zero pixel between two valid neighbours in a row, then a column,
            that agree within 3 %) with the nearer of the two.

    Returns:
        (dst.height, dst.width) float32 depth along dst's z axis; where several source
        pixels land on one pixel the nearest wins; 0 where none land.
    """
    depth = np.asarray(depth_m, dtype=np.float32)
    if depth.shape != (src.height, src.width):
        raise ValueError(f"depth_m must be ({src.height}, {src.width}), got {depth.shape}")
    R_key = tuple(tuple(float(x) for x in row) for row in np.asarray(R_dst_src, dtype=np.float64))
    ax, ay, az = _rotated_rays(src, R_key)
    tx, ty, tz = (float(x) for x in np.asarray(t_dst_src_m, dtype=np.float64).reshape(3))
    valid = depth > 0
    z = depth[valid]
    # p_dst = z * (R @ ray) + t, evaluated only on valid pixels, in float32 (sub-mm error).
    zc = z * az[valid] + tz
    keep = zc > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.float32(1.0) / zc
        uc = np.rint((z * ax[valid] + tx) * inv * np.float32(dst.fx) + np.float32(dst.cx))
        vc = np.rint((z * ay[valid] + ty) * inv * np.float32(dst.fy) + np.float32(dst.cy))
    keep &= (uc >= 0) & (uc < dst.width) & (vc >= 0) & (vc < dst.height)
    flat = vc[keep].astype(np.int64) * dst.width + uc[keep].astype(np.int64)
    zbuf = np.full(dst.width * dst.height, np.inf, dtype=np.float32)
    np.minimum.at(zbuf, flat, zc[keep])  # z-buffer: the nearest surface wins a shared pixel
    zbuf[np.isinf(zbuf)] = 0.0
    out = zbuf.reshape(dst.height, dst.width)
    if fill_gaps:
        # Only magnification (dst focal > src focal) leaves sampling gaps; elsewhere a
        # missing pixel is a real hole of the sensor and stays missing.
        out = _fill_one_pixel_gaps(out, rows=dst.fx > src.fx, cols=dst.fy > src.fy)
    return out


def _fill_one_pixel_gaps(depth: np.ndarray, *, rows: bool, cols: bool, rel_tol: float = 0.03) -> np.ndarray:
    out = depth.copy()
    # rows, then columns (fills the crossings of gap rows and gap columns)
    for axis in [a for a, on in ((1, rows), (0, cols)) if on]:
        d = out if axis == 1 else out.T
        mid, left, right = d[:, 1:-1], d[:, :-2], d[:, 2:]
        ok = (mid == 0) & (left > 0) & (right > 0) & (np.abs(left - right) <= rel_tol * np.minimum(left, right))
        mid[ok] = np.minimum(left, right)[ok]
    return out


def register_depth_to_color(depth_m: np.ndarray, calib: DepthCalibration = KINECT_V1_CALIBRATION,
                            color_intrinsics: CameraIntrinsics | None = None) -> np.ndarray:
    """Unregistered depth (metres, depth-camera pixels) -> depth registered to the colour image.

    Args:
        depth_m: (calib.depth.height, calib.depth.width) float depth in metres, 0 = no reading.
        calib: the device calibration (default: Kinect v1, Burrus).
        color_intrinsics: the colour image's intrinsics (default ``calib.color``).

    Returns:
        (H, W) float32 metres along the colour camera's z axis, pixel-aligned with colour.
    """
    color = calib.color if color_intrinsics is None else color_intrinsics
    return reproject_depth(depth_m, calib.depth, color, calib.R, calib.t_m)


def unregister_depth_from_color(depth_m: np.ndarray, calib: DepthCalibration = KINECT_V1_CALIBRATION,
                                color_intrinsics: CameraIntrinsics | None = None) -> np.ndarray:
    """The inverse mapping: colour-registered depth -> the depth camera's own image.

    For writers of raw formats (fakenect) and fake devices that start from registered
    (e.g. synthetic) depth. Resampling twice loses a few pixels at depth edges.
    """
    color = calib.color if color_intrinsics is None else color_intrinsics
    R = calib.R
    return reproject_depth(depth_m, color, calib.depth, R.T, -R.T @ calib.t_m)
