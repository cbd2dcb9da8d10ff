"""Ground truth from the synthetic body's geometry: part ellipsoids and the NISA classes.

The NISA classes are measured exactly as docs/nisa_definitions.md (shared/docs) defines them,
from the rendered body (not from the pose parameters), and combined with the project's one
Table II implementation (woz_console.perception.table_ii).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from kinect_io.body import MODEL_PARTS, PART_LABELS, Ellipsoid
from kinect_io.synthetic.kinematics import Body
from kinect_io.synthetic.raycast import Primitive
from woz_console.perception.table_ii import classify


@dataclass(frozen=True)
class TruthThresholds:
    """The definitions' thresholds (docs/nisa_definitions.md, paper II-A)."""

    toward_max_deg: float = 3.0
    neutral_max_deg: float = 15.0
    upright_max_deg: float = 5.0
    lean_named_deg: float = 8.0
    arm_front_margin_m: float = 0.02  # "in front of the chest's front surface by a couple of cm"


THRESHOLDS = TruthThresholds()

# Fixed sample of the unit capsule / ball (deterministic, shared by every frame).
_UNIT_SAMPLES = np.random.default_rng(20120912).uniform(-1.0, 1.0, (4000, 3))


def _samples(p: Primitive, n: int = 600) -> np.ndarray:
    """Points uniformly filling the primitive (world or camera frame, as the primitive is)."""
    h = p.half_len
    q = _UNIT_SAMPLES * np.array([1.0, 1.0, 1.0 + h])
    z = np.clip(q[:, 2], -h, h)
    inside = (q[:, 0] ** 2 + q[:, 1] ** 2 + (q[:, 2] - z) ** 2) <= 1.0
    q = q[inside][:n]
    return p.center_m + (q * p.scale_m) @ p.R.T


def part_ellipsoids(prims: list[Primitive], n_samples: int = 600) -> dict[str, Ellipsoid]:
    """Moment-equivalent ellipsoid of each model part's solid (union of its primitives).

    The ellipsoid has the solid's centroid and second moments (a solid ellipsoid of semi-axis
    a has variance a²/5 along it): the same quantity the paper's iterative moment analysis
    estimates from the visible points (II-F).
    """
    out: dict[str, Ellipsoid] = {}
    for name in MODEL_PARTS:
        label = int(PART_LABELS[name])
        # eyes and lips are tiny insets inside the head: leave them out of the solid
        mine = [p for p in prims if p.label == label and p.owner == 0 and p.mat_lo not in (5, 6)]
        if not mine:
            continue
        pts, wts = [], []
        for p in mine:
            s = _samples(p, n_samples)
            # weight by volume per sample; halve overlaps so the union is not double-counted
            cover = np.sum([o.contains(s) for o in mine], axis=0)
            pts.append(s)
            wts.append(np.full(len(s), p.volume_m3() / len(s)) / np.maximum(cover, 1))
        P = np.concatenate(pts)
        w = np.concatenate(wts)
        c = (w[:, None] * P).sum(0) / w.sum()
        D = P - c
        cov = (w[:, None, None] * D[:, :, None] * D[:, None, :]).sum(0) / w.sum()
        ev, evec = np.linalg.eigh(cov)
        order = np.argsort(ev)[::-1]
        ev, evec = ev[order], evec[:, order]
        if np.linalg.det(evec) < 0:
            evec[:, 2] *= -1
        out[name] = Ellipsoid(c, np.sqrt(5.0 * np.maximum(ev, 0)), evec)
    return out


class LazyEllipsoids(Mapping):
    """The part ellipsoids of one frame, computed on first access (transition frames are a new
    solid every frame; most consumers never read their ellipsoids)."""

    def __init__(self, compute) -> None:
        self._compute = compute
        self._value: dict | None = None

    def _get(self) -> dict:
        if self._value is None:
            self._value = self._compute()
            self._compute = None
        return self._value

    def __getitem__(self, key):
        return self._get()[key]

    def __iter__(self):
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())


def _yaw_class(deg: float, th: TruthThresholds) -> str:
    a = abs(deg)
    return "T" if a <= th.toward_max_deg else ("N" if a <= th.neutral_max_deg else "A")


@dataclass(frozen=True)
class NisaTruth:
    upper_trunk: str
    lower_trunk: str
    lean: str
    arm_left: str
    arm_right: str
    arms: str
    level: str
    finer: int
    upper_trunk_yaw_deg: float
    lower_trunk_yaw_deg: float
    lean_pitch_deg: float
    lean_roll_deg: float
    #: distance of each feature from its nearest class boundary (deg or m); small = ambiguous
    margins: dict


def nisa_truth(body: Body, camera_world_m: np.ndarray, chest_half_depth_m: float,
               th: TruthThresholds = THRESHOLDS) -> NisaTruth:
    """The true NISA features of a posed body (world frame: Z up), seen from the camera."""
    J, F = body.joints, body.frames
    up = np.array([0.0, 0.0, 1.0])

    def yaw(R: np.ndarray, origin: np.ndarray) -> float:
        los = camera_world_m - origin
        los[2] = 0.0
        los /= np.linalg.norm(los)
        f = R[:, 1].copy()
        f[2] = 0.0
        f /= np.linalg.norm(f)
        return float(np.degrees(np.arctan2(np.cross(los, f) @ up, los @ f)))

    yu = yaw(F["upper_trunk"], J["chest_centre"])
    yl = yaw(F["lower_trunk"], 0.5 * (J["hip_centre"] + J["waist"]))
    # Lean: hip centre -> shoulder centre, split along the horizontal line of sight (pitch,
    # + = shoulders closer to the camera) and sideways (roll, + = to the person's left).
    hip = 0.5 * (J["left_hip"] + J["right_hip"])
    sho = 0.5 * (J["left_shoulder"] + J["right_shoulder"])
    v = sho - hip
    los = camera_world_m - hip
    los[2] = 0.0
    los /= np.linalg.norm(los)
    left = np.cross(up, los)  # facing the camera, the person's left
    pitch = float(np.degrees(np.arctan2(v @ los, v @ up)))
    roll = float(np.degrees(np.arctan2(v @ left, v @ up)))
    big = max(abs(pitch), abs(roll))
    if big <= th.upright_max_deg:
        lean = "upright"
    elif big >= th.lean_named_deg or big > 0.5 * (th.upright_max_deg + th.lean_named_deg):
        lean = ("forward" if pitch > 0 else "back") if abs(pitch) >= abs(roll) else ("left" if roll > 0 else "right")
    else:
        lean = "upright"
    lean_margin = min(abs(big - th.upright_max_deg), abs(big - th.lean_named_deg)) \
        if th.upright_max_deg < big < th.lean_named_deg else (
        th.upright_max_deg - big if big <= th.upright_max_deg else big - th.lean_named_deg)
    # Arms, in the upper trunk's own frame (y = its forward axis), relative to the chest's
    # front surface (+d) and back surface (-d).
    R_u, c_u = F["upper_trunk"], J["chest_centre"]
    arm_cls, arm_margin = {}, {}
    for side in ("left", "right"):
        e, w = J[f"{side}_elbow"], J[f"{side}_wrist"]
        hand, tip = J[f"{side}_hand"], J[f"{side}_hand_tip"]
        fore = [e + k / 6.0 * (w - e) for k in range(7)] + [hand, tip]
        y = np.array([(p - c_u) @ R_u[:, 1] for p in fore])
        front = y.max() - chest_half_depth_m - th.arm_front_margin_m
        y_wh = np.array([(p - c_u) @ R_u[:, 1] for p in (w, hand)])
        back = -chest_half_depth_m - y_wh.max()
        if front > 0:
            arm_cls[side], arm_margin[side] = "T", float(front)
        elif back > 0:
            arm_cls[side], arm_margin[side] = "A", float(back)
        else:
            arm_cls[side], arm_margin[side] = "N", float(min(-front, -back))
    level, finer, arms = classify(_yaw_class(yu, th), _yaw_class(yl, th), lean,
                                  arm_cls["left"], arm_cls["right"])

    def yaw_margin(d):
        a = abs(d)
        return min(abs(a - th.toward_max_deg), abs(a - th.neutral_max_deg))

    return NisaTruth(
        upper_trunk=_yaw_class(yu, th), lower_trunk=_yaw_class(yl, th), lean=lean,
        arm_left=arm_cls["left"], arm_right=arm_cls["right"], arms=str(arms), level=str(level),
        finer=int(finer), upper_trunk_yaw_deg=yu, lower_trunk_yaw_deg=yl, lean_pitch_deg=pitch,
        lean_roll_deg=roll,
        margins={"upper_trunk_deg": yaw_margin(yu), "lower_trunk_deg": yaw_margin(yl),
                 "lean_deg": float(lean_margin), "arm_left_m": arm_margin["left"],
                 "arm_right_m": arm_margin["right"]})
