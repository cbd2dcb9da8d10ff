"""The articulated synthetic person: pose parameters -> joints and primitives in the world frame.

World frame (this package only): X right (as the camera sees it), Y forward horizontally away
from the camera, Z up (gravity), floor at Z = 0, metres. A person's own frame has x = their
right, y = their forward, z = up; facing the camera their right is -X, so their left arm shows
on the image's right (docs/conventions.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from kinect_io.body import PartLabel
from kinect_io.synthetic.anthropometry import BodyShape
from kinect_io.synthetic.appearance import Appearance
from kinect_io.synthetic.arms import ArmState, arm_states
from kinect_io.synthetic.raycast import Primitive

# Material ids (index into a person's albedo table, see render.py).
SKIN, HAIR, SHIRT, TROUSERS, SHOES, EYE, LIPS = range(7)


def _norm(v) -> float:
    """Length of a 3-vector (np.linalg.norm is slow for single small vectors)."""
    v = np.asarray(v, dtype=np.float64)
    return math.sqrt(float(v @ v))


@dataclass(frozen=True)
class Person:
    """A person's body and appearance (fixed for a scenario)."""

    shape: BodyShape
    appearance: Appearance
    seed: int = 0


@dataclass(frozen=True, eq=False)
class Pose:
    """Pose parameters. Angles in degrees.

    upper/lower_yaw_deg: trunk yaw about gravity from facing the camera, + = turned towards the
    person's left (counter-clockwise seen from above). lean_pitch_deg: + = shoulders towards the
    camera (forward); lean_roll_deg: + = shoulders towards the person's left. Both lean angles
    rotate the trunk about the hip centre in the line-of-sight frame. arms: (left, right)
    ArmStates (None = from arm_config). sway_deg: (forward, left) whole-body sway about the ankles.
    """

    upper_yaw_deg: float = 0.0
    lower_yaw_deg: float = 0.0
    lean_pitch_deg: float = 0.0
    lean_roll_deg: float = 0.0
    arm_config: str = "at_sides"
    mirror: bool = False
    head_turn: float = 0.6
    arms: tuple[ArmState, ArmState] | None = None
    sway_deg: tuple[float, float] = (0.0, 0.0)
    gait_phase: float | None = None  # walking: leg swing phase (radians), None = standing

    def with_arms(self, shape: BodyShape) -> "Pose":
        if self.arms is not None:
            return self
        return replace(self, arms=arm_states(self.arm_config, shape, mirror=self.mirror))


@dataclass(frozen=True, eq=False)
class Placement:
    """Where the person stands: floor point under the hip centre (world), facing the camera."""

    x_m: float
    y_m: float
    camera_xy_m: tuple[float, float] = (0.0, 0.0)

    @property
    def base_frame(self) -> np.ndarray:
        """R_world_person0 (columns right, forward, up) facing the camera horizontally."""
        f = np.array([self.camera_xy_m[0] - self.x_m, self.camera_xy_m[1] - self.y_m, 0.0])
        f /= _norm(f)
        u = np.array([0.0, 0.0, 1.0])
        return np.stack([_cross(f, u), f, u], axis=1)


def rot(axis: np.ndarray, deg: float) -> np.ndarray:
    """Rotation matrix about a unit axis (Rodrigues)."""
    a = np.asarray(axis, float) / _norm(axis)
    t = np.radians(deg)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K


def _cross(a, b) -> np.ndarray:
    """3-vector cross product (np.cross is slow for single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _frame_along(z_dir: np.ndarray, x_hint: np.ndarray) -> np.ndarray:
    z = z_dir / _norm(z_dir)
    x = x_hint - (x_hint @ z) * z
    if _norm(x) < 1e-6:
        x = _cross(z, [0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else _cross(z, [1.0, 0, 0])
    x /= _norm(x)
    return np.stack([x, _cross(z, x), z], axis=1)


def _capsule(p0, p1, rx, ry, label, mat_lo, *, x_hint=(1.0, 0, 0), cap=None, mat_hi=-1,
             split_from_p0_m=None, owner=0) -> Primitive:
    """Scaled capsule from p0 to p1 (cap = cap height, default = the smaller radius)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    axis = p1 - p0
    length = float(_norm(axis))
    R = _frame_along(axis, np.asarray(x_hint, float))
    cz = min(rx, ry) if cap is None else cap
    half = max(length / 2.0 - cz, 0.0) / cz
    split = -1e9 if split_from_p0_m is None else split_from_p0_m - length / 2.0
    return Primitive(0.5 * (p0 + p1), R, np.array([rx, ry, cz]), half, int(label), mat_lo,
                     mat_hi, split, owner)


def _ellipsoid(c, R, radii, label, mat, *, mat_hi=-1, split_m=-1e9, owner=0) -> Primitive:
    return Primitive(np.asarray(c, float), np.asarray(R, float), np.asarray(radii, float), 0.0,
                     int(label), mat, mat_hi, split_m, owner)


@dataclass(frozen=True, eq=False)
class Body:
    """A posed body in the world frame: joints, part frames and render primitives."""

    joints: dict[str, np.ndarray]
    frames: dict[str, np.ndarray]  # "upper_trunk", "lower_trunk", "head": R_world_part
    primitives: list[Primitive] = field(default_factory=list)


def build_body(person: Person, pose: Pose, place: Placement, *, owner: int = 0) -> Body:
    """Forward kinematics: pose + placement -> joints, part frames and primitives (world)."""
    S = person.shape
    app = person.appearance
    H = S.stature_m
    pose = pose.with_arms(S)
    F0 = place.base_frame
    r0, f0, up = F0[:, 0], F0[:, 1], F0[:, 2]
    ground = np.array([place.x_m, place.y_m, 0.0])
    # Lean about the hip centre, in the line-of-sight frame (pitch about the person's lateral
    # axis: forward = towards the camera; roll about the line of sight: + = to their left).
    R_lean = rot(f0, -pose.lean_roll_deg) @ rot(r0, -pose.lean_pitch_deg)
    Rz = lambda deg: rot(up, deg)  # noqa: E731
    hip_c = ground + up * S.hip_z_m
    # Yaw is measured against each trunk's own line of sight to the camera; a lean moves the
    # chest sideways, so offset the commanded yaw by the change of line of sight (<= ~5 deg at
    # 1 m) to keep the true yaw equal to the commanded one.
    cam_xy = np.array([place.camera_xy_m[0], place.camera_xy_m[1], 0.0])

    def los_offset_deg(dz: float) -> float:
        c = hip_c + R_lean @ (up * dz)
        a, b = cam_xy - ground, cam_xy - c
        b[2] = a[2] = 0.0
        return float(np.degrees(np.arctan2(_cross(a, b) @ up, a @ b)))

    d_upper = los_offset_deg((S.ratios.shoulder_height + S.ratios.chest_height - 0.045) / 2 * H - S.hip_z_m)
    d_lower = los_offset_deg((S.waist_z_m - S.hip_z_m) / 2)
    R_lower = R_lean @ Rz(pose.lower_yaw_deg + d_lower) @ F0
    R_upper = R_lean @ Rz(pose.upper_yaw_deg + d_upper) @ F0
    head_yaw = pose.upper_yaw_deg * (1.0 - pose.head_turn) + d_upper
    R_head = R_lean @ Rz(head_yaw) @ F0
    R_legs = Rz(pose.lower_yaw_deg) @ F0
    up_t = lambda R, dz: hip_c + R[:, 2] * dz  # noqa: E731  point on the trunk axis

    J: dict[str, np.ndarray] = {"hip_centre": hip_c}
    waist = up_t(R_lower, S.waist_z_m - S.hip_z_m)
    J["waist"] = waist
    sh_c = up_t(R_upper, S.shoulder_z_m - S.hip_z_m - 0.02 * H)
    J["shoulder_centre"] = sh_c
    prims: list[Primitive] = []
    lab = PartLabel

    # --- trunk -------------------------------------------------------------------------------
    hem_from_hip = (app.hem_height_ratio - S.ratios.hip_height) * H
    # Lower trunk: hips to waist, flat-ish ends so it meets the upper trunk at a belt line
    # (each trunk twists on its own, so they cannot be one solid).
    lt_bot = up_t(R_lower, -0.012 * H)
    lt_top = up_t(R_lower, S.waist_z_m - S.hip_z_m - 0.002 * H)
    prims.append(_capsule(lt_bot, lt_top, 0.92 * S.hip_half_breadth_m, S.hip_half_depth_m, lab.LOWER_TRUNK,
                          TROUSERS, x_hint=R_lower[:, 0], cap=0.03 * H, mat_hi=SHIRT,
                          split_from_p0_m=hem_from_hip + 0.012 * H, owner=owner))
    # Upper trunk: chest (waist to below the shoulders) + a shoulder yoke, a horizontal capsule
    # between the shoulder joints whose round ends become the shoulders.
    chest_lo = up_t(R_upper, S.waist_z_m - S.hip_z_m - 0.008 * H)
    chest_top = up_t(R_upper, S.shoulder_z_m - S.hip_z_m - 0.03 * H)
    prims.append(_capsule(chest_lo, chest_top, S.chest_half_breadth_m, S.chest_half_depth_m,
                          lab.UPPER_TRUNK, SHIRT, x_hint=R_upper[:, 0], cap=0.045 * H, owner=owner))
    yoke_c = sh_c - R_upper[:, 2] * 0.012 * H
    sh_half = S.shoulder_half_breadth_m
    prims.append(_capsule(yoke_c - R_upper[:, 0] * sh_half, yoke_c + R_upper[:, 0] * sh_half,
                          0.75 * S.chest_half_depth_m, 0.028 * H * S.girth ** 0.5, lab.UPPER_TRUNK, SHIRT,
                          x_hint=R_upper[:, 1], owner=owner))
    J["chest_centre"] = 0.5 * (chest_lo + chest_top)

    # --- neck and head -------------------------------------------------------------------------
    neck_bot = sh_c - R_upper[:, 2] * 0.01 * H
    head_r = S.head_radii_m
    head_c = sh_c + R_upper[:, 2] * (S.chin_z_m - S.shoulder_z_m + 0.02 * H + head_r[2]) \
        + R_head[:, 1] * 0.008 * H
    neck_top = head_c - R_head[:, 2] * head_r[2] * 0.55 - R_head[:, 1] * 0.01 * H
    prims.append(_capsule(neck_bot, neck_top, S.neck_r_m, S.neck_r_m * 0.95, lab.HEAD, SKIN,
                          x_hint=R_upper[:, 0], owner=owner))
    prims.append(_ellipsoid(head_c, R_head, head_r, lab.HEAD, SKIN, owner=owner))
    vol = app.hair_volume
    hair_r = head_r * np.array([1.02 + 0.05 * vol, 1.0 + 0.05 * vol, 0.93 + 0.06 * vol])
    hair_c = head_c + R_head[:, 2] * (0.10 + 0.03 * vol) * head_r[2] - R_head[:, 1] * 0.14 * head_r[1]
    prims.append(_ellipsoid(hair_c, R_head, hair_r, lab.HEAD, SKIN, mat_hi=HAIR,
                            split_m=-0.05 * head_r[2], owner=owner))
    # Eyes and lips: small dark / reddish insets on the face (so the face is not a flat blob).
    for s in (-1.0, 1.0):
        eye_c = head_c + R_head @ np.array([s * 0.36 * head_r[0], 0.86 * head_r[1], 0.18 * head_r[2]])
        prims.append(_ellipsoid(eye_c, R_head, head_r * np.array([0.16, 0.12, 0.07]), lab.HEAD, EYE,
                                owner=owner))
    lip_c = head_c + R_head @ np.array([0.0, 0.88 * head_r[1], -0.52 * head_r[2]])
    prims.append(_ellipsoid(lip_c, R_head, head_r * np.array([0.26, 0.1, 0.06]), lab.HEAD, LIPS,
                            owner=owner))
    J["head_centre"] = head_c
    J["chin"] = head_c + R_head @ np.array([0.0, 0.6 * head_r[1], -head_r[2]])

    # --- arms ----------------------------------------------------------------------------------
    sleeve_m = app.sleeve_fraction * S.upper_arm_m
    for side_name, s, st in (("left", -1.0, pose.arms[0]), ("right", 1.0, pose.arms[1])):
        sho = sh_c + R_upper[:, 0] * s * S.shoulder_half_breadth_m
        elb = sho + S.upper_arm_m * (R_upper @ st.upper_dir)
        wri = elb + S.forearm_m * (R_upper @ st.fore_dir)
        hand_d = R_upper @ st.hand_dir
        hand_end = wri + 0.82 * S.hand_m * hand_d
        J[f"{side_name}_shoulder"], J[f"{side_name}_elbow"], J[f"{side_name}_wrist"] = sho, elb, wri
        J[f"{side_name}_hand"] = 0.5 * (wri + hand_end)
        J[f"{side_name}_hand_tip"] = hand_end
        ua_lab = lab.LEFT_UPPER_ARM if s < 0 else lab.RIGHT_UPPER_ARM
        la_lab = lab.LEFT_LOWER_ARM if s < 0 else lab.RIGHT_LOWER_ARM
        prims.append(_capsule(sho, elb, S.upper_arm_r_m, S.upper_arm_r_m, ua_lab, SHIRT,
                              mat_hi=SKIN, split_from_p0_m=sleeve_m, owner=owner))
        fore_split = sleeve_m - S.upper_arm_m  # > 0: the sleeve reaches past the elbow
        prims.append(_capsule(elb, wri, S.forearm_r_m, S.forearm_r_m * 0.85, la_lab,
                              SHIRT if fore_split > 0 else SKIN, mat_hi=SKIN if fore_split > 0 else -1,
                              split_from_p0_m=fore_split if fore_split > 0 else None,
                              x_hint=R_upper[:, 1], owner=owner))
        # Hand: flat capsule, its breadth across the forearm's "palm" direction.
        breadth_hint = _cross(hand_d, R_upper[:, 0] * s)
        if _norm(breadth_hint) < 1e-3:
            breadth_hint = R_upper[:, 1]
        prims.append(_capsule(wri, hand_end, S.hand_half_breadth_m, S.hand_half_thickness_m, la_lab,
                              SKIN, x_hint=breadth_hint, cap=S.hand_half_thickness_m * 1.6,
                              owner=owner))

    # --- legs (lower body) ---------------------------------------------------------------------
    for side_name, s in (("left", -1.0), ("right", 1.0)):
        swing = 0.0 if pose.gait_phase is None else 22.0 * np.sin(pose.gait_phase + (0 if s > 0 else np.pi))
        Rleg = rot(R_legs[:, 0], -swing) @ R_legs
        hip_j = ground + up * (S.hip_z_m + 0.01 * H) + R_legs[:, 0] * s * (S.hip_half_breadth_m - 0.9 * S.thigh_r_m)
        knee = hip_j - Rleg[:, 2] * (S.hip_z_m + 0.01 * H - S.knee_z_m)
        ankle = knee - Rleg[:, 2] * (S.knee_z_m - S.ankle_z_m)
        J[f"{side_name}_hip"], J[f"{side_name}_knee"], J[f"{side_name}_ankle"] = hip_j, knee, ankle
        prims.append(_capsule(hip_j, knee, S.thigh_r_m, S.thigh_r_m * 0.95, lab.LOWER_BODY, TROUSERS,
                              owner=owner))
        prims.append(_capsule(knee, ankle, S.calf_r_m, S.calf_r_m, lab.LOWER_BODY, TROUSERS, owner=owner))
        foot_c = ankle + Rleg[:, 1] * 0.3 * S.foot_length_m - up * 0.35 * S.ankle_z_m
        prims.append(_ellipsoid(foot_c, Rleg, [S.foot_half_breadth_m * 1.1, 0.55 * S.foot_length_m,
                                               0.75 * S.ankle_z_m], lab.LOWER_BODY, SHOES, owner=owner))
    J["ankle_centre"] = 0.5 * (J["left_ankle"] + J["right_ankle"])

    body = Body(J, {"upper_trunk": R_upper, "lower_trunk": R_lower, "head": R_head}, prims)
    if pose.sway_deg != (0.0, 0.0):
        body = _sway(body, pose.sway_deg, F0, ground)
    return body


def sway_transform(sway_deg: tuple[float, float], place: Placement) -> tuple[np.ndarray, np.ndarray]:
    """(R_world, pivot_world) of the rigid whole-body sway about the ankle line."""
    F0 = place.base_frame
    R = rot(F0[:, 1], -sway_deg[1]) @ rot(F0[:, 0], -sway_deg[0])
    return R, np.array([place.x_m, place.y_m, 0.05])


def _sway(body: Body, sway_deg: tuple[float, float], F0: np.ndarray, ground: np.ndarray) -> Body:
    """Rigid sway of the whole body about the ankle line (small angles)."""
    R = rot(F0[:, 1], -sway_deg[1]) @ rot(F0[:, 0], -sway_deg[0])
    pivot = ground + F0[:, 2] * 0.05
    tf = lambda p: pivot + R @ (p - pivot)  # noqa: E731
    prims = [replace(p, center_m=tf(p.center_m), R=R @ p.R) for p in body.primitives]
    return Body({k: tf(v) for k, v in body.joints.items()},
                {k: R @ v for k, v in body.frames.items()}, prims)
