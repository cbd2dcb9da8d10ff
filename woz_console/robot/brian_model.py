"""Kinematic model of the simulated Brian: gesture/expression targets -> segment poses and face shape."""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec3 = tuple[float, float, float]

# Frame "brian": origin on the floor under the torso, x forward (towards the participant),
# y to Brian's own left, z up, metres. Left/right are Brian's own (docs/robot_protocol.md).


@dataclass(frozen=True)
class BodyDimensions:
    """Proportions of a seated-height adult humanoid like Brian 2.0 (Fig. 1 of the paper), metres."""

    pedestal_top_z_m: float = 0.90
    waist_z_m: float = 1.10
    shoulder_z_m: float = 1.35
    shoulder_half_width_m: float = 0.20
    neck_top_z_m: float = 1.45
    head_center_z_m: float = 1.56
    head_radius_m: float = 0.11
    upper_arm_m: float = 0.28
    lower_arm_m: float = 0.26
    trunk_radius_m: float = 0.14
    arm_radius_m: float = 0.04


@dataclass(frozen=True)
class FaceShape:
    """Face parameters: mouth_curve -1 (sad) .. +1 (smile); mouth_open 0..1; brow_raise -1..1;
    brow_tilt_deg > 0 raises the inner brow ends (sad/worried), < 0 lowers them (thinking);
    eye_open 0..1."""

    mouth_curve: float = 0.0
    mouth_open: float = 0.0
    brow_raise: float = 0.0
    brow_tilt_deg: float = 0.0
    eye_open: float = 0.8


# Target faces per expression (schema.EXPRESSIONS).
FACES: dict[str, FaceShape] = {
    "neutral": FaceShape(),
    "smile": FaceShape(mouth_curve=0.8, brow_raise=0.2, eye_open=0.7),
    "sad": FaceShape(mouth_curve=-0.7, brow_tilt_deg=20.0, eye_open=0.6),
    "surprised": FaceShape(mouth_open=0.6, brow_raise=0.8, eye_open=1.0),
    "thinking": FaceShape(mouth_curve=-0.1, brow_raise=0.1, brow_tilt_deg=-12.0, eye_open=0.7),
}


@dataclass(frozen=True)
class Segment:
    """A limb/trunk segment drawn as a capsule from start_m to end_m (frame "brian")."""

    name: str
    start_m: Vec3
    end_m: Vec3
    radius_m: float


@dataclass(frozen=True)
class BrianPose:
    """Everything needed to draw Brian at one moment.

    segments: pedestal, lower_trunk, upper_trunk, neck, {left,right}_{upper,lower}_arm.
    R_brian_head: rows of the head rotation (head frame axes: x face normal, y left, z up).
    """

    t_s: float
    segments: tuple[Segment, ...]
    head_center_m: Vec3
    head_radius_m: float
    head_yaw_rad: float
    head_pitch_rad: float
    R_brian_head: tuple[Vec3, Vec3, Vec3]
    left_hand_m: Vec3
    right_hand_m: Vec3
    face: FaceShape
    gesture: str
    expression: str
    speech_text: str
    speaking: bool

    def segment(self, name: str) -> Segment:
        return next(s for s in self.segments if s.name == name)


@dataclass(frozen=True)
class ArmTarget:
    hand_m: Vec3
    elbow_hint: Vec3  # which way the elbow bends (need not be unit)


REST_LEFT = ArmTarget((0.10, 0.23, 0.83), (-1.0, 0.3, 0.0))
REST_RIGHT = ArmTarget((0.10, -0.23, 0.83), (-1.0, -0.3, 0.0))
# Gestures hold their posture until the next behaviour; "cross_arms" is a resting posture in
# the repetitive stage (Section III.4), the rest return to the neutral rest when done.
HOLD_GESTURES = frozenset({"cross_arms"})
TRANSITION_S = 0.5


def arm_targets(gesture: str, t_s: float) -> tuple[ArmTarget, ArmTarget]:
    """(left, right) arm targets of a gesture at gesture time t_s (oscillations use t_s)."""
    if gesture == "wave":  # right forearm up, hand swinging sideways at 1.5 Hz (Section III.1)
        swing = 0.09 * math.sin(2 * math.pi * 1.5 * t_s)
        return REST_LEFT, ArmTarget((0.12, -0.42 + swing, 1.62), (0.1, -0.6, -1.0))
    if gesture == "point":  # right arm stretched forward, towards the participant
        return REST_LEFT, ArmTarget((0.50, -0.26, 1.38), (0.0, -1.0, -0.5))
    if gesture == "cross_arms":  # forearms crossed in front of the chest (Fig. 3c)
        return (ArmTarget((0.24, -0.16, 1.14), (0.2, 1.0, -0.5)),
                ArmTarget((0.20, 0.16, 1.11), (0.2, -1.0, -0.5)))
    if gesture == "hand_on_head":  # right hand resting on the top of the head (Fig. 3d)
        return REST_LEFT, ArmTarget((0.0, -0.07, 1.68), (0.1, -1.0, 0.3))
    if gesture == "open_arms":
        return (ArmTarget((0.30, 0.55, 1.25), (0.0, 0.5, -1.0)),
                ArmTarget((0.30, -0.55, 1.25), (0.0, -0.5, -1.0)))
    return REST_LEFT, REST_RIGHT  # none, nod, shake_head


def head_angles(gesture: str, t_s: float) -> tuple[float, float]:
    """(yaw, pitch) in radians; pitch > 0 looks down."""
    if gesture == "nod":
        return 0.0, 0.2 * (1 - math.cos(2 * math.pi * 1.2 * t_s))  # 0..0.4 rad, 1.2 Hz
    if gesture == "shake_head":
        return 0.35 * math.sin(2 * math.pi * 1.5 * t_s), 0.0
    if gesture == "hand_on_head":
        return 0.0, 0.1
    if gesture == "point":
        return -0.15, 0.0
    return 0.0, 0.0


def _add(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _scale(a: Vec3, k: float) -> Vec3:
    return (a[0] * k, a[1] * k, a[2] * k)


def _dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a: Vec3) -> float:
    return math.sqrt(_dot(a, a))


def lerp(a: Vec3, b: Vec3, k: float) -> Vec3:
    return _add(a, _scale(_sub(b, a), k))


def solve_arm(shoulder: Vec3, target: ArmTarget, upper_m: float, lower_m: float) -> tuple[Vec3, Vec3]:
    """Two-link inverse kinematics: (elbow, hand) reaching for target.hand_m, elbow towards the hint.

    Unreachable targets are clamped to the reachable shell (the arm stretches towards them).
    """
    to_hand = _sub(target.hand_m, shoulder)
    d = _norm(to_hand)
    d = min(max(d, abs(upper_m - lower_m) + 1e-6, 1e-6), upper_m + lower_m - 1e-6)
    u = _scale(to_hand, 1.0 / max(_norm(to_hand), 1e-9))
    hint = _sub(target.elbow_hint, _scale(u, _dot(target.elbow_hint, u)))
    if _norm(hint) < 1e-9:
        hint = (0.0, 0.0, -1.0) if abs(u[2]) < 0.9 else (-1.0, 0.0, 0.0)
        hint = _sub(hint, _scale(u, _dot(hint, u)))
    v = _scale(hint, 1.0 / _norm(hint))
    cos_a = (upper_m ** 2 + d ** 2 - lower_m ** 2) / (2 * upper_m * d)
    a = math.acos(max(-1.0, min(1.0, cos_a)))
    elbow = _add(shoulder, _add(_scale(u, upper_m * math.cos(a)), _scale(v, upper_m * math.sin(a))))
    return elbow, _add(shoulder, _scale(u, d))


def blend_face(a: FaceShape, b: FaceShape, k: float) -> FaceShape:
    mix = lambda x, y: x + (y - x) * k  # noqa: E731
    return FaceShape(mix(a.mouth_curve, b.mouth_curve), mix(a.mouth_open, b.mouth_open),
                     mix(a.brow_raise, b.brow_raise), mix(a.brow_tilt_deg, b.brow_tilt_deg),
                     mix(a.eye_open, b.eye_open))


def smoothstep(x: float) -> float:
    x = min(1.0, max(0.0, x))
    return x * x * (3 - 2 * x)


def head_rotation(yaw: float, pitch: float) -> tuple[Vec3, Vec3, Vec3]:
    """R = Rz(yaw) @ Ry(pitch), rows; pitch > 0 tips the face normal (x) down."""
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    return ((cy * cp, -sy, cy * sp), (sy * cp, cy, sy * sp), (-sp, 0.0, cp))


@dataclass(frozen=True)
class Posture:
    """Hand targets and head angles the pose is blended from/to."""

    left: ArmTarget
    right: ArmTarget
    yaw_rad: float
    pitch_rad: float
    face: FaceShape

    @staticmethod
    def of(gesture: str, expression: str, t_s: float) -> "Posture":
        left, right = arm_targets(gesture, t_s)
        yaw, pitch = head_angles(gesture, t_s)
        return Posture(left, right, yaw, pitch, FACES.get(expression, FACES["neutral"]))

    def blend(self, other: "Posture", k: float) -> "Posture":
        arm = lambda a, b: ArmTarget(lerp(a.hand_m, b.hand_m, k), lerp(a.elbow_hint, b.elbow_hint, k))  # noqa: E731
        return Posture(arm(self.left, other.left), arm(self.right, other.right),
                       self.yaw_rad + (other.yaw_rad - self.yaw_rad) * k,
                       self.pitch_rad + (other.pitch_rad - self.pitch_rad) * k,
                       blend_face(self.face, other.face, k))


def build_pose(posture: Posture, *, t_s: float, gesture: str, expression: str, speech_text: str,
               speaking: bool, dims: BodyDimensions = BodyDimensions()) -> BrianPose:
    """Forward model: a posture -> drawable segments (+ talking mouth while speaking)."""
    d = dims
    ls, rs = (0.0, d.shoulder_half_width_m, d.shoulder_z_m), (0.0, -d.shoulder_half_width_m, d.shoulder_z_m)
    l_elbow, l_hand = solve_arm(ls, posture.left, d.upper_arm_m, d.lower_arm_m)
    r_elbow, r_hand = solve_arm(rs, posture.right, d.upper_arm_m, d.lower_arm_m)
    face = posture.face
    if speaking:  # mouth flaps at ~4 Hz syllable rate
        flap = 0.5 * (1 + math.sin(2 * math.pi * 4.0 * t_s))
        face = FaceShape(face.mouth_curve, max(face.mouth_open, 0.15 + 0.45 * flap), face.brow_raise,
                         face.brow_tilt_deg, face.eye_open)
    segments = (
        Segment("pedestal", (0.0, 0.0, 0.0), (0.0, 0.0, d.pedestal_top_z_m), d.trunk_radius_m * 1.2),
        Segment("lower_trunk", (0.0, 0.0, d.pedestal_top_z_m), (0.0, 0.0, d.waist_z_m), d.trunk_radius_m),
        Segment("upper_trunk", (0.0, 0.0, d.waist_z_m), (0.0, 0.0, d.shoulder_z_m), d.trunk_radius_m * 1.1),
        Segment("neck", (0.0, 0.0, d.shoulder_z_m), (0.0, 0.0, d.neck_top_z_m), 0.045),
        Segment("left_upper_arm", ls, l_elbow, d.arm_radius_m),
        Segment("left_lower_arm", l_elbow, l_hand, d.arm_radius_m * 0.9),
        Segment("right_upper_arm", rs, r_elbow, d.arm_radius_m),
        Segment("right_lower_arm", r_elbow, r_hand, d.arm_radius_m * 0.9),
    )
    return BrianPose(t_s=t_s, segments=segments, head_center_m=(0.0, 0.0, d.head_center_z_m),
                     head_radius_m=d.head_radius_m, head_yaw_rad=posture.yaw_rad,
                     head_pitch_rad=posture.pitch_rad,
                     R_brian_head=head_rotation(posture.yaw_rad, posture.pitch_rad),
                     left_hand_m=l_hand, right_hand_m=r_hand, face=face, gesture=gesture,
                     expression=expression, speech_text=speech_text, speaking=speaking)
