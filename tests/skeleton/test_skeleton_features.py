"""Joint -> NISA feature geometry on constructed skeletons: each T/N/A, each lean, yaw sign, missing joints."""

import numpy as np
import pytest

from woz_console.perception.types import UNKNOWN
from woz_console.skeleton.features import classify_skeleton, skeleton_features
from woz_console.skeleton.joints import Skeleton


def _rot(axis, deg):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    a = np.radians(deg)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


# Body frame columns (left, up, forward) in world coordinates, where world = a level camera:
# the person faces the camera, so their left is +x (image right), up is -y, forward is -z.
BODY = np.stack([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]], axis=1)

# Arm joint centres in the body frame (left, up, forward) relative to the hip centre, for the
# person's LEFT arm (the right arm mirrors x). Forward 0.12 m = the chest front surface.
ARMS = {
    "sides": (((0.20, 0.22, 0.0), (0.21, -0.05, 0.02)), "N"),
    "crossed": (((0.20, 0.30, 0.08), (-0.12, 0.38, 0.16)), "T"),
    "behind_back": (((0.20, 0.25, -0.08), (0.05, 0.05, -0.18)), "A"),
    "hands_on_hips": (((0.30, 0.25, -0.03), (0.14, 0.05, 0.03)), "N"),
    "reach_to_robot": (((0.20, 0.45, 0.25), (0.15, 0.45, 0.50)), "T"),
    "hand_to_chin": (((0.15, 0.35, 0.16), (0.02, 0.62, 0.14)), "T"),
    "grazing_chest": (((0.20, 0.30, 0.03), (-0.05, 0.35, 0.135)), "N"),  # 1.5 cm proud: not T
}


def person(*, upper_yaw=0.0, lower_yaw=0.0, pitch=0.0, roll=0.0, arm_left="sides", arm_right="sides",
           distance=2.0, camera_pitch=0.0, drop=()):
    """A skeleton in the camera frame; yaw + = turned toward the person's left, pitch + = forward,
    roll + = toward the person's left; camera_pitch tilts the camera down (gravity != -y)."""
    up_w = np.array([0, -1.0, 0])
    hip_w = np.array([0.0, 0.3, distance])
    R_lower = _rot(up_w, lower_yaw) @ BODY
    # lean about the hip centre: pitch about the body's left axis, roll about its forward axis
    R_upper = _rot(up_w, upper_yaw) @ BODY
    lean = _rot(R_upper[:, 0], pitch) @ _rot(R_upper[:, 2], -roll)
    R_upper = lean @ R_upper

    def up_body(p):
        return hip_w + R_upper @ np.asarray(p, float)

    def low_body(p):
        return hip_w + R_lower @ np.asarray(p, float)

    j = {"hip_center": low_body((0, 0, 0)), "hip_left": low_body((0.09, 0, 0)), "hip_right": low_body((-0.09, 0, 0)),
         "spine": up_body((0, 0.2, 0)), "shoulder_center": up_body((0, 0.5, 0)),
         "shoulder_left": up_body((0.18, 0.5, 0)), "shoulder_right": up_body((-0.18, 0.5, 0)),
         "head": up_body((0, 0.75, 0))}
    for side, cfg, sign in (("left", arm_left, 1.0), ("right", arm_right, -1.0)):
        (elbow, hand), _ = ARMS[cfg]
        j[f"elbow_{side}"] = up_body((sign * elbow[0], elbow[1], elbow[2]))
        j[f"hand_{side}"] = up_body((sign * hand[0], hand[1], hand[2]))
    R_cam_world = _rot([1.0, 0, 0], camera_pitch)
    joints = {k: R_cam_world @ v for k, v in j.items() if k not in drop}
    return Skeleton(0.0, 0, joints, source="test"), R_cam_world @ up_w


@pytest.mark.parametrize("config", sorted(ARMS))
@pytest.mark.parametrize("camera_pitch", [0.0, 15.0])
def test_each_arm_class(config, camera_pitch):
    expected = ARMS[config][1]
    sk, up = person(arm_left=config, camera_pitch=camera_pitch)
    f = skeleton_features(sk, up_cam=up)
    assert f.arm_left.value == expected, f.arm_left
    assert f.arm_right.value == "N"
    assert f.arm_left.margin is not None and f.arm_left.margin >= 0
    if config == "grazing_chest":
        assert f.arm_left.margin < 0.01  # just short of "a couple of centimetres": low confidence


@pytest.mark.parametrize("config", ["crossed", "behind_back"])
def test_arms_measured_in_the_trunk_frame_when_turned(config):
    # Turned 40 deg: raw camera depth would misjudge the arm; the trunk frame does not.
    sk, up = person(upper_yaw=40.0, lower_yaw=40.0, arm_left=config, arm_right=config)
    f = skeleton_features(sk, up_cam=up)
    assert f.arm_left.value == f.arm_right.value == ARMS[config][1]


@pytest.mark.parametrize("yaw, cls", [(0.0, "T"), (2.0, "T"), (-2.5, "T"), (6.0, "N"), (-12.0, "N"),
                                      (20.0, "A"), (-70.0, "A")])
@pytest.mark.parametrize("camera_pitch", [0.0, 12.0])
def test_trunk_yaw_classes_and_sign(yaw, cls, camera_pitch):
    sk, up = person(upper_yaw=yaw, lower_yaw=-yaw / 2, camera_pitch=camera_pitch)
    f = skeleton_features(sk, up_cam=up)
    assert f.upper_trunk.value == cls
    assert f.upper_trunk.measure_deg == pytest.approx(yaw, abs=1e-6)  # + = toward the person's left
    assert f.lower_trunk.measure_deg == pytest.approx(-yaw / 2, abs=1e-6)


def test_swapped_left_right_reads_as_facing_away():
    sk, up = person()
    swapped = {k.replace("left", "#").replace("right", "left").replace("#", "right"): v
               for k, v in sk.joints.items()}
    f = skeleton_features(Skeleton(0.0, 0, swapped), up_cam=up)
    assert f.upper_trunk.value == f.lower_trunk.value == "A"
    assert abs(f.upper_trunk.measure_deg) == pytest.approx(180.0) and "faces away" in f.upper_trunk.reason


@pytest.mark.parametrize("pitch, roll, cls", [(0, 0, "upright"), (3, -3, "upright"), (12, 0, "forward"),
                                              (-10, 2, "back"), (1, 11, "left"), (0, -9, "right")])
@pytest.mark.parametrize("camera_pitch", [0.0, 10.0])
def test_lean_cases(pitch, roll, cls, camera_pitch):
    sk, up = person(pitch=pitch, roll=roll, camera_pitch=camera_pitch)
    f = skeleton_features(sk, up_cam=up)
    assert f.lean.value == cls, f.lean
    # the lean does not leak into the trunk yaw (T stays T)
    assert f.upper_trunk.value == "T" and f.lower_trunk.value == "T"


def test_table_ii_through_the_shared_code():
    _, acc = classify_skeleton(**_sk_up(person(arm_left="crossed")))
    assert (acc.level, acc.finer) == ("IV", 12)
    _, acc = classify_skeleton(**_sk_up(person(upper_yaw=8.0, pitch=-12.0)))  # N/T + back -> III, arms N
    assert (acc.level, acc.finer) == ("III", 8)
    _, acc = classify_skeleton(**_sk_up(person(upper_yaw=30, lower_yaw=25, arm_left="behind_back",
                                              arm_right="behind_back")))
    assert (acc.level, acc.finer) == ("I", 1)


def _sk_up(pair):
    sk, up = pair
    return {"sk": sk, "up_cam": up}


def test_missing_joints_give_unknown_with_reasons():
    sk, up = person(arm_left="crossed", drop=("hand_right",))
    f, acc = classify_skeleton(sk, up_cam=up)
    assert f.arm_right.value == UNKNOWN and "right hand not tracked" in f.arm_right.reason
    assert f.arms.value == "T"  # the other arm is T: the pattern is T either way
    assert (acc.level, acc.finer) == ("IV", 12)

    sk, up = person(drop=("hand_right",))
    f, acc = classify_skeleton(sk, up_cam=up)
    assert f.arms.value == UNKNOWN and acc.level == "IV" and acc.finer is None and "arms" in acc.reason

    sk, up = person(drop=("hip_left", "hip_center"))
    f, acc = classify_skeleton(sk, up_cam=up)
    assert f.lower_trunk.value == UNKNOWN and "left joint not tracked" in f.lower_trunk.reason
    assert f.lean.value == UNKNOWN and "hip centre" in f.lean.reason
    assert acc.level == UNKNOWN and acc.finer is None and "lower trunk" in acc.reason

    sk, up = person(drop=("shoulder_left",))
    f, acc = classify_skeleton(sk, up_cam=up)
    assert f.upper_trunk.value == UNKNOWN and f.arm_left.value == UNKNOWN and "shoulders" in f.arm_left.reason
    assert acc.level == UNKNOWN


def test_centre_joints_fall_back_to_side_midpoints():
    sk, up = person(pitch=12.0, drop=("shoulder_center", "hip_center"))
    assert skeleton_features(sk, up_cam=up).lean.value == "forward"
