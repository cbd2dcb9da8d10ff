"""Arm configurations of the synthetic person: two-bone IK targets in the upper trunk's frame."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinect_io.synthetic.anthropometry import BodyShape

#: Every arm configuration the scene can show (paper Fig. 4 letters where they come from).
ARM_CONFIGS: tuple[str, ...] = (
    "at_sides",
    "crossed_front",               # Fig. 4(d), 4(h)
    "both_behind_back",
    "hand_to_chin_on_other_arm",   # Fig. 4(a)
    "hand_on_head_other_behind",   # Fig. 4(b)
    "hands_behind_leaning_forward",  # Fig. 4(e) (the config also sets a forward lean)
    "grasp_other_elbow",           # Fig. 4(g)
    "hands_clasped_front",
    "reach_toward_robot",
    "hands_on_hips",
)

#: The arm classes (left, right) each configuration is designed to produce (docs/nisa_definitions.md);
#: ground truth is measured from the geometry, tests check it matches this. For asymmetric
#: configurations the "active" arm is the right one unless mirrored.
EXPECTED_ARMS: dict[str, tuple[str, str]] = {
    "at_sides": ("N", "N"),
    "crossed_front": ("T", "T"),
    "both_behind_back": ("A", "A"),
    "hand_to_chin_on_other_arm": ("T", "T"),
    "hand_on_head_other_behind": ("A", "T"),
    "hands_behind_leaning_forward": ("A", "A"),
    "grasp_other_elbow": ("T", "T"),
    "hands_clasped_front": ("T", "T"),
    "reach_toward_robot": ("N", "T"),
    "hands_on_hips": ("N", "N"),
}


def _norm(v) -> float:
    """Length of a 3-vector (np.linalg.norm is slow for single small vectors)."""
    v = np.asarray(v, dtype=np.float64)
    return math.sqrt(float(v @ v))


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / (_norm(v) + 1e-12)


@dataclass(frozen=True, eq=False)
class ArmState:
    """One arm as unit directions in the upper trunk's frame (x right, y forward, z up)."""

    upper_dir: np.ndarray
    fore_dir: np.ndarray
    hand_dir: np.ndarray


def slerp(a: np.ndarray, b: np.ndarray, w: float) -> np.ndarray:
    """Great-circle interpolation of unit vectors (w in [0, 1])."""
    a, b = _unit(a), _unit(b)
    c = float(np.clip(a @ b, -1.0, 1.0))
    ang = np.arccos(c)
    if ang < 1e-6:
        return a
    if ang > np.pi - 1e-3:  # antipodal: go round through an orthogonal direction
        ortho = _unit(np.cross(a, [0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.cross(a, [1.0, 0, 0]))
        return slerp(a, ortho, 2 * w) if w < 0.5 else slerp(ortho, b, 2 * w - 1)
    return _unit((np.sin((1 - w) * ang) * a + np.sin(w * ang) * b) / np.sin(ang))


def interpolate_arm(a: ArmState, b: ArmState, w: float) -> ArmState:
    return ArmState(slerp(a.upper_dir, b.upper_dir, w), slerp(a.fore_dir, b.fore_dir, w),
                    slerp(a.hand_dir, b.hand_dir, w))


def two_bone_ik(shoulder: np.ndarray, target: np.ndarray, l1: float, l2: float,
                pole: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and wrist positions reaching ``target`` (clamped to reach), elbow towards ``pole``."""
    d_vec = target - shoulder
    d = float(np.clip(_norm(d_vec), abs(l1 - l2) + 1e-3, l1 + l2 - 1e-4))
    axis = _unit(d_vec)
    cos_a = (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d)
    sin_a = np.sqrt(max(0.0, 1 - cos_a * cos_a))
    perp = pole - (pole @ axis) * axis
    perp = _unit(perp if _norm(perp) > 1e-6 else np.cross(axis, [1.0, 0, 0]))
    elbow = shoulder + l1 * (cos_a * axis + sin_a * perp)
    wrist = elbow + l2 * _unit(shoulder + d * axis - elbow)
    return elbow, wrist


def _state(shoulder, target, shape: BodyShape, pole, hand_dir=None) -> ArmState:
    elbow, wrist = two_bone_ik(np.asarray(shoulder, float), np.asarray(target, float),
                               shape.upper_arm_m, shape.forearm_m, _unit(pole))
    fore = _unit(wrist - elbow)
    return ArmState(_unit(elbow - shoulder), fore, _unit(hand_dir) if hand_dir is not None else fore)


def arm_states(config: str, shape: BodyShape, *, mirror: bool = False) -> tuple[ArmState, ArmState]:
    """(left, right) arm states of a configuration, in the upper trunk frame with origin at the
    shoulder centre. ``mirror`` swaps the roles of the arms in asymmetric configurations."""
    if config not in ARM_CONFIGS:
        raise ValueError(f"unknown arm configuration {config!r}")
    H = shape.stature_m
    sh = shape.shoulder_half_breadth_m
    cb, cd = shape.chest_half_breadth_m, shape.chest_half_depth_m
    hip_hb, hip_hd = shape.hip_half_breadth_m, shape.hip_half_depth_m
    waist_hb = shape.waist_half_breadth_m
    rfa, rw = shape.forearm_r_m, shape.wrist_r_m
    reach = shape.upper_arm_m + shape.forearm_m
    # Heights relative to the shoulder centre (which sits 0.02 H below the acromion line).
    z_of = lambda ratio: (ratio - shape.ratios.shoulder_height + 0.02) * H  # noqa: E731
    # a = the active arm's side (+1 right, -1 left); b = the other arm.
    a = -1.0 if mirror else 1.0
    b = -a
    S = {+1.0: np.array([sh, 0.0, 0.0]), -1.0: np.array([-sh, 0.0, 0.0])}

    def side(s):
        hang_x = s * max(sh + 0.015 * H, hip_hb + rfa + 0.02)
        return _state(S[s], [hang_x, 0.02 * H, -0.975 * reach + 0.0], shape, [0.0, -1.0, 0.05])

    def behind(s, cross=0.0):
        tgt = [-s * cross + s * 0.02, -(hip_hd + rw + 0.05), z_of(0.535)]
        return _state(S[s], tgt, shape, [s * 1.0, -0.8, 0.2], hand_dir=[-s, -0.2, -0.3])

    def across(s, y_extra, z_ratio, x_frac=0.75):
        tgt = [-s * cb * x_frac, cd + rfa + y_extra, z_of(z_ratio)]
        return _state(S[s], tgt, shape, [s * 1.0, 0.25, -0.7], hand_dir=[-s, 0.1, 0.1])

    if config == "at_sides":
        st = {+1.0: side(+1.0), -1.0: side(-1.0)}
    elif config == "crossed_front":
        st = {a: across(a, 0.045, 0.680), b: across(b, 0.025, 0.650)}
    elif config in ("both_behind_back", "hands_behind_leaning_forward"):
        st = {a: behind(a, 0.01), b: behind(b, 0.0)}
    elif config == "hand_to_chin_on_other_arm":
        support = _state(S[b], [-b * cb * 0.45, cd + rfa + 0.03, z_of(0.640)], shape,
                         [b * 1.0, 0.25, -0.7], hand_dir=[-b * 0.5, 0.2, 1.0])
        chin = [a * 0.012 * H, cd + 0.035 * H, z_of(shape.ratios.chin_height - 0.035)]
        st = {a: _state(S[a], chin, shape, [a * 0.3, 0.3, -1.0], hand_dir=[0.0, 0.3, 1.0]),
              b: support}
    elif config == "hand_on_head_other_behind":
        top = [a * 0.05 * H, 0.008 * H, z_of(0.935)]
        st = {a: _state(S[a], top, shape, [a * 0.5, 1.0, 0.0], hand_dir=[-a * 1.0, 0.0, 0.7]),
              b: behind(b, 0.0)}
    elif config == "grasp_other_elbow":
        passive = across(b, 0.03, 0.600, x_frac=0.5)
        elbow_b = S[b] + shape.upper_arm_m * passive.upper_dir
        grip = elbow_b + np.array([a * 0.02, 0.06, 0.01])
        st = {b: passive, a: _state(S[a], grip, shape, [a * 1.0, 0.2, -0.8], hand_dir=[-a, 0.2, 0.0])}
    elif config == "hands_clasped_front":
        def clasp(s):
            tgt = [s * 0.06, cd + 0.075, z_of(0.535)]
            return _state(S[s], tgt, shape, [s * 1.0, -0.2, -0.5], hand_dir=[-s * 0.45, 0.25, -1.0])
        st = {+1.0: clasp(+1.0), -1.0: clasp(-1.0)}
    elif config == "reach_toward_robot":
        tgt = S[a] + 0.96 * reach * _unit([a * 0.05, 1.0, -0.12])
        st = {a: _state(S[a], tgt, shape, [0.0, 0.0, -1.0]), b: side(b)}
    elif config == "hands_on_hips":
        def hip(s):
            tgt = [s * (max(waist_hb * 1.05, 0.97 * hip_hb) + rw + 0.012), 0.004 * H, z_of(0.575)]
            return _state(S[s], tgt, shape, [s * 1.0, -0.6, 0.0], hand_dir=[-s * 0.3, 0.6, -0.8])
        st = {+1.0: hip(+1.0), -1.0: hip(-1.0)}
    else:  # pragma: no cover - guarded above
        raise AssertionError(config)
    return st[-1.0], st[+1.0]
