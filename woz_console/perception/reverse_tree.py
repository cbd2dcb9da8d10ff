"""Paper II-F / Results: the seven-ellipsoid reverse-tree model, with occluded parts estimated from adjoining ones.

Split out of ellipsoids.py unchanged (ef05785).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Mapping

import numpy as np

from kinect_io.body import MODEL_PARTS, Ellipsoid
from woz_console.perception.types import EllipsoidModel

if TYPE_CHECKING:
    from woz_console.perception.ellipsoids import FitFailure

# Default semi-axes (long, middle, short) in metres when a part was never seen: half of ANSUR II
# / Drillis & Contini (1966) segment sizes for an adult of ~1.7 m (head height 0.23, breadth
# 0.155; upper trunk (shoulder-waist) 0.45 x chest breadth 0.33 x depth 0.25; lower trunk
# 0.2 x 0.31 x 0.24; upper arm 0.186 H = 0.32 x 0.09; lower arm + hand 0.254 H = 0.43 x 0.07).
DEFAULT_RADII_M: Mapping[str, tuple[float, float, float]] = {
    "head": (0.115, 0.098, 0.078), "upper_trunk": (0.225, 0.165, 0.125),
    "lower_trunk": (0.155, 0.12, 0.10),
    "left_upper_arm": (0.16, 0.045, 0.045), "right_upper_arm": (0.16, 0.045, 0.045),
    "left_lower_arm": (0.215, 0.035, 0.035), "right_lower_arm": (0.215, 0.035, 0.035),
}

# Paper II-F: the reverse tree. Head and lower arms are the base; the upper trunk hangs under
# the head, the lower trunk under the upper trunk, each upper arm between its lower arm's
# elbow end and the shoulder. Fitting and estimation run in this order.
TREE_ORDER: tuple[str, ...] = ("head", "left_lower_arm", "right_lower_arm", "upper_trunk",
                               "lower_trunk", "left_upper_arm", "right_upper_arm")
TREE_PARENTS: Mapping[str, tuple[str, ...]] = {
    "head": (), "left_lower_arm": (), "right_lower_arm": (),
    "upper_trunk": ("head",), "lower_trunk": ("upper_trunk",),
    "left_upper_arm": ("left_lower_arm", "upper_trunk"),
    "right_upper_arm": ("right_lower_arm", "upper_trunk"),
}


def long_axis(e: Ellipsoid) -> np.ndarray:
    return e.R[:, 0]


def axis_end(e: Ellipsoid, toward: np.ndarray) -> np.ndarray:
    """The end of the ellipsoid's long axis nearer the point `toward`."""
    a = long_axis(e) * e.radii_m[0]
    p1, p2 = e.center_m + a, e.center_m - a
    return p1 if np.linalg.norm(p1 - toward) <= np.linalg.norm(p2 - toward) else p2


def _frame_from_long(long_dir: np.ndarray, hint: np.ndarray) -> np.ndarray:
    """Right-handed R with column 0 = long_dir and column 1 as close to `hint` as possible."""
    x = long_dir / np.linalg.norm(long_dir)
    y = hint - (hint @ x) * x
    if np.linalg.norm(y) < 1e-6:
        y = np.cross(x, np.array([1.0, 0.0, 0.0]))
        if np.linalg.norm(y) < 1e-6:
            y = np.cross(x, np.array([0.0, 0.0, 1.0]))
    y /= np.linalg.norm(y)
    return np.stack([x, y, np.cross(x, y)], axis=1)


def _radii(name: str, previous: EllipsoidModel | None) -> np.ndarray:
    if previous is not None and name in previous.parts and not previous.parts[name].estimated:
        return previous.parts[name].radii_m.copy()
    return np.array(DEFAULT_RADII_M[name])


def person_axes(up_cam: np.ndarray, trunk_center: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(toward_robot, person_left) horizontal unit vectors for a person facing the camera."""
    toward = -trunk_center - (-trunk_center @ up_cam) * up_cam
    toward /= np.linalg.norm(toward)
    return toward, np.cross(up_cam, toward)


def shoulder_point(upper_trunk: Ellipsoid, side: str, up_cam: np.ndarray) -> np.ndarray:
    """The shoulder joint of `side` ("left"/"right", the person's) from the upper trunk ellipsoid."""
    up_axis = long_axis(upper_trunk)
    if up_axis @ up_cam < 0:
        up_axis = -up_axis
    _, left = person_axes(up_cam, upper_trunk.center_m)
    lateral = left - (left @ up_axis) * up_axis
    lateral /= np.linalg.norm(lateral)
    # The ellipsoid's half-breadth along the lateral direction.
    Q = upper_trunk.R @ np.diag(upper_trunk.radii_m ** 2) @ upper_trunk.R.T
    half_breadth = float(np.sqrt(lateral @ Q @ lateral))
    sign = 1.0 if side == "left" else -1.0
    return upper_trunk.center_m + 0.8 * upper_trunk.radii_m[0] * up_axis + sign * 0.85 * half_breadth * lateral


def build_model(fits: Mapping[str, Ellipsoid | FitFailure], *, up_cam: np.ndarray,
                previous: EllipsoidModel | None = None) -> EllipsoidModel:
    """The seven-part reverse-tree model: fitted parts as they are, missing ones estimated.

    Estimation (paper, Results: "ellipsoid parameters from previous frames and the present
    location of adjoining body parts"): sizes from the previous model (or anthropometric
    defaults), placed against the adjoining part of the reverse tree. Estimated parts carry
    ``estimated=True`` and are never used to measure a NISA feature.
    """
    up = np.asarray(up_cam, dtype=np.float64)
    up /= np.linalg.norm(up)
    parts: dict[str, Ellipsoid] = {n: e for n, e in fits.items() if isinstance(e, Ellipsoid)}
    shift = np.zeros(3)
    if previous is not None and "upper_trunk" in parts and "upper_trunk" in previous.parts:
        shift = parts["upper_trunk"].center_m - previous.parts["upper_trunk"].center_m

    def moved(prev: Ellipsoid) -> Ellipsoid:
        return Ellipsoid(prev.center_m + shift, prev.radii_m, prev.R, True)

    # Trunks and head first (the arms need the shoulders).
    if "upper_trunk" not in parts:
        r = _radii("upper_trunk", previous)
        if "head" in parts:
            head = parts["head"]
            center = head.center_m - up * (head.radii_m[0] + 0.04 + r[0])
        elif previous is not None and "upper_trunk" in previous.parts:
            center = previous.parts["upper_trunk"].center_m
        else:
            center = None
        if center is not None:
            toward, left = person_axes(up, center)
            parts["upper_trunk"] = Ellipsoid(center, r, np.stack([up, left, np.cross(up, left)], 1), True)
    if "head" not in parts and "upper_trunk" in parts:
        if previous is not None and "head" in previous.parts:
            parts["head"] = moved(previous.parts["head"])
        else:
            ut = parts["upper_trunk"]
            r = _radii("head", previous)
            toward, left = person_axes(up, ut.center_m)
            parts["head"] = Ellipsoid(ut.center_m + up * (ut.radii_m[0] + 0.04 + r[0]), r,
                                      np.stack([up, left, np.cross(up, left)], 1), True)
    if "lower_trunk" not in parts and "upper_trunk" in parts:
        ut = parts["upper_trunk"]
        r = _radii("lower_trunk", previous)
        axis = long_axis(ut) if long_axis(ut) @ up > 0 else -long_axis(ut)
        toward, left = person_axes(up, ut.center_m)
        parts["lower_trunk"] = Ellipsoid(ut.center_m - axis * (ut.radii_m[0] + r[0]), r,
                                         _frame_from_long(axis, left), True)
    if "upper_trunk" not in parts:
        return EllipsoidModel(parts=_ordered(parts))  # nothing to hang arms on

    ut = parts["upper_trunk"]
    for side in ("left", "right"):
        lower, upper = f"{side}_lower_arm", f"{side}_upper_arm"
        shoulder = shoulder_point(ut, side, up)
        if upper not in parts:
            r = _radii(upper, previous)
            if lower in parts:
                elbow = axis_end(parts[lower], shoulder)
            else:
                elbow = shoulder - up * 2.0 * r[0]
            seg = elbow - shoulder
            length = float(np.linalg.norm(seg))
            if length < 1e-3:
                seg, length = -up, 2.0 * r[0]
            r = np.array([0.5 * length, r[1], r[2]])
            parts[upper] = Ellipsoid(shoulder + 0.5 * seg, r, _frame_from_long(seg, np.cross(up, seg)), True)
        if lower not in parts:
            ua = parts[upper]
            elbow = axis_end(ua, 2.0 * ua.center_m - shoulder)  # the end away from the shoulder
            if previous is not None and lower in previous.parts:
                prev = previous.parts[lower]
                direction = long_axis(prev)
                prev_elbow = axis_end(prev, elbow - shift)
                if (prev.center_m - prev_elbow) @ direction < 0:
                    direction = -direction
                parts[lower] = Ellipsoid(elbow + direction * prev.radii_m[0], prev.radii_m, prev.R, True)
            else:
                r = _radii(lower, previous)
                direction = elbow - shoulder
                direction /= max(np.linalg.norm(direction), 1e-9)
                parts[lower] = Ellipsoid(elbow + direction * r[0], r,
                                         _frame_from_long(direction, np.cross(up, direction)), True)
    return EllipsoidModel(parts=_ordered(parts))


def _ordered(parts: Mapping[str, Ellipsoid]) -> dict[str, Ellipsoid]:
    return {n: parts[n] for n in MODEL_PARTS if n in parts}
