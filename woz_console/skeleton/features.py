"""The paper's NISA features [II-A] from a 3D skeleton (12 joints), with the main pipeline's own measuring code.

Every measurement goes through woz_console.perception.nisa_features (trunk_yaw_deg,
orientation_from_yaw, lean_from_centres, arm_class, TrunkFrame) with the same
ClassificationConfig thresholds, and the level through perception.accessibility (Table II via
table_ii): only the *geometry* fed to them comes from joints instead of ellipsoids.

Joints are joint centres (inside the body, as the Kinect SDK / OpenNI report them; BlazePose
landmarks lifted onto the depth surface are pushed back to centres in blazepose.py). A joint is
not a chest surface, so the chest's front and back surfaces are estimated: the trunk's mid-plane
passes through the shoulder joints and the chest extends one anthropometric half-depth in front
of and behind it (SkeletonFeatureConfig). The lower arm is its elbow -> hand joint line, as the
pipeline measures the lower-arm ellipsoid's axis (arm_class takes axis points from either).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from woz_console.perception.accessibility import accessibility
from woz_console.perception.classification_config import ClassificationConfig
from woz_console.perception.nisa_features import (TrunkFrame, arm_class, lean_from_centres,
                                                  orientation_from_yaw, trunk_yaw_deg)
from woz_console.perception.table_ii import Orientation, combine_arms
from woz_console.perception.types import UNKNOWN, Accessibility, Feature, NisaFeatures
from woz_console.skeleton.joints import Skeleton

CAMERA_UP = (0.0, -1.0, 0.0)  # camera y points down: "up" when nothing better is known


@dataclass(frozen=True)
class SkeletonFeatureConfig:
    """How joint centres become the surfaces the NISA features are measured against (ours, cited)."""

    # Chest depth (front to back at the chest): ANSUR II means ~0.25 m (men) / ~0.23 m (women)
    # (Gordon et al. 2014, NATICK/TR-15/007; the synthetic person uses the same 0.140 H). The
    # shoulder joints sit near the thorax's mid-depth, so the front and back surfaces are
    # +-0.12 m from the trunk mid-plane through them.
    chest_half_depth_m: float = 0.12
    # Points sampled along elbow -> hand (the lower arm's axis, as the pipeline samples the
    # lower-arm ellipsoid's axis for arm_class).
    lower_arm_samples: int = 9
    classification: ClassificationConfig = field(default_factory=ClassificationConfig)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _centre(sk: Skeleton, name: str, left: str, right: str) -> np.ndarray | None:
    """A centre joint, else the midpoint of its two side joints, else None."""
    p = sk.get(name)
    if p is not None:
        return np.asarray(p, float)
    a, b = sk.get(left), sk.get(right)
    if a is None or b is None:
        return None
    return (np.asarray(a, float) + np.asarray(b, float)) / 2


def line_orientation(left_cam: np.ndarray | None, right_cam: np.ndarray | None, up_cam: np.ndarray, *,
                     name: str, config: ClassificationConfig = ClassificationConfig()) -> Feature:
    """Trunk orientation from a left-right joint line (shoulders or hips): its facing normal's yaw.

    The frontal plane contains the line and the vertical, so its normal is up x line
    (horizontal); trunk_yaw_deg measures it against the line of sight, signed (+ = turned
    toward the person's left).
    """
    if left_cam is None or right_cam is None:
        missing = [s for s, p in (("left", left_cam), ("right", right_cam)) if p is None]
        return Feature(UNKNOWN, reason=f"{name}: {' and '.join(missing)} joint not tracked")
    up = _unit(np.asarray(up_cam, float))
    line = np.asarray(left_cam, float) - np.asarray(right_cam, float)
    horizontal = line - (line @ up) * up
    if np.linalg.norm(horizontal) < 0.05:  # under 5 cm apart across: side-on or a bad joint
        return Feature(UNKNOWN, reason=f"{name}: left and right joints nearly coincide seen from above "
                                       f"({np.linalg.norm(horizontal) * 100:.1f} cm): orientation not measurable")
    # The frontal normal on the chest's side: line x up points where the person faces (their
    # left is on their facing direction's left). trunk_yaw_deg treats the normal as a line
    # (an ellipsoid has no front); joints know left from right, so a trunk whose chest faces
    # away from the camera is measured as turned past 90 deg, i.e. Away.
    facing = np.cross(horizontal, up)
    centre = (np.asarray(left_cam, float) + np.asarray(right_cam, float)) / 2
    yaw = trunk_yaw_deg(facing, centre, up)
    if facing @ -centre < 0:
        yaw = float(np.copysign(180.0 - abs(yaw), -yaw) if yaw != 0 else 180.0)  # the opposite direction
        f = orientation_from_yaw(yaw, config)
        return Feature(f.value, measure_deg=f.measure_deg, margin=f.margin,
                       reason=f"{name} faces away from the camera (its left joint is on the camera's left)")
    return orientation_from_yaw(yaw, config)


def skeleton_trunk_frame(sk: Skeleton, up_cam: np.ndarray,
                         config: SkeletonFeatureConfig = SkeletonFeatureConfig()) -> TrunkFrame | None:
    """The upper trunk's frame from joints: origin at the shoulder centre, (left, up, forward).

    up = hip centre -> shoulder centre (gravity when the hips are missing), forward = the
    frontal-plane normal (perpendicular to the shoulder line and up) on the camera's side,
    left = up x forward. None without both shoulders.
    """
    sl, sr = sk.get("shoulder_left"), sk.get("shoulder_right")
    if sl is None or sr is None:
        return None
    sl, sr = np.asarray(sl, float), np.asarray(sr, float)
    origin = (sl + sr) / 2
    hip = _centre(sk, "hip_center", "hip_left", "hip_right")
    up = _unit(np.asarray(up_cam, float))
    if hip is not None and (origin - hip) @ up > 0:
        up = _unit(origin - hip)
    across = sl - sr
    across = across - (across @ up) * up
    if np.linalg.norm(across) < 1e-6:
        return None
    forward = _unit(np.cross(up, across))
    if forward @ -origin < 0:
        forward = -forward
    left = np.cross(up, forward)
    if left @ across < 0:
        # The person's left shoulder lies on the other side: they face away from the camera.
        # Forward then points away from the camera (their chest is on the far side).
        forward, left = -forward, -left
    half = config.chest_half_depth_m
    return TrunkFrame(origin, np.stack([left, up, forward], axis=1), half, half)


def arm_feature(sk: Skeleton, side: str, frame: TrunkFrame | None,
                config: SkeletonFeatureConfig = SkeletonFeatureConfig()) -> Feature:
    """One arm's T/N/A from its elbow and hand joints against the estimated chest surfaces.

    The elbow->hand joint line is the lower arm's axis (arm_class's T test: any of it more than
    arm_front_margin_m in front of the chest front); the hand joint is the hand for the A test
    (the pipeline's hand_fraction takes the distal share of an ellipsoid axis that runs to the
    fingertips; a joint line ends at the hand already). An untracked hand -> UNKNOWN (an elbow
    alone does not say where the hand is).
    """
    if frame is None:
        return Feature(UNKNOWN, reason="shoulders not tracked: no upper-trunk frame for the arms")
    hand = sk.get(f"hand_{side}")
    if hand is None:
        return Feature(UNKNOWN, reason=f"{side} hand not tracked")
    hand = np.asarray(hand, float)
    elbow = sk.get(f"elbow_{side}")
    elbow = hand if elbow is None else np.asarray(elbow, float)
    w = np.linspace(0.0, 1.0, max(config.lower_arm_samples, 2))[:, None]
    line = frame.to_trunk(elbow + w * (hand - elbow))
    note = "" if sk.get(f"elbow_{side}") is not None else f"{side} elbow not tracked: hand only"
    f = arm_class(line, frame.chest_front_m, frame.back_m, hand_points_in_trunk_frame=line[-1:],
                  config=config.classification)
    return Feature(f.value, measure_m=f.measure_m, margin=f.margin, reason=f.reason or note)


def skeleton_features(sk: Skeleton, *, up_cam: np.ndarray = np.array(CAMERA_UP),
                      config: SkeletonFeatureConfig = SkeletonFeatureConfig()) -> NisaFeatures:
    """The six NISA features of one skeleton (camera frame), as docs/nisa_definitions.md defines them.

    Args:
        sk: joint centres in the camera frame (metres); untracked joints absent.
        up_cam: the vertical (gravity) in camera coordinates, as the pipeline's Initialisation.
    """
    cfg = config.classification
    up = _unit(np.asarray(up_cam, float))
    upper = line_orientation(sk.get("shoulder_left"), sk.get("shoulder_right"), up, name="upper trunk", config=cfg)
    lower = line_orientation(sk.get("hip_left"), sk.get("hip_right"), up, name="lower trunk", config=cfg)
    shoulders = _centre(sk, "shoulder_center", "shoulder_left", "shoulder_right")
    hips = _centre(sk, "hip_center", "hip_left", "hip_right")
    if shoulders is None or hips is None:
        lean = Feature(UNKNOWN, reason="lean: " + " and ".join(
            n for n, p in (("shoulder centre", shoulders), ("hip centre", hips)) if p is None) + " not tracked")
    else:
        lean = lean_from_centres(shoulders, hips, up, config=cfg)
    frame = skeleton_trunk_frame(sk, up, config)
    left, right = arm_feature(sk, "left", frame, config), arm_feature(sk, "right", frame, config)
    return NisaFeatures(upper_trunk=upper, lower_trunk=lower, lean=lean, arm_left=left, arm_right=right,
                        arms=combined_arms(left, right))


def combined_arms(left: Feature, right: Feature) -> Feature:
    """table_ii.combine_arms on two arm features; with one arm unknown only a T on the other decides.

    Mirrors the pipeline's handling (nisa_features): T wins whatever the other arm is.
    """
    if left.known and right.known:
        margins = [f.margin for f in (left, right) if f.margin is not None]
        return Feature(str(combine_arms(left.value, right.value)), margin=min(margins) if margins else None)
    if str(Orientation.T) in (left.value, right.value):
        return Feature(str(Orientation.T), reason="one arm unknown; the other is T")
    return Feature(UNKNOWN, reason="; ".join(f.reason for f in (left, right) if not f.known))


def classify_skeleton(sk: Skeleton, *, up_cam: np.ndarray = np.array(CAMERA_UP),
                      config: SkeletonFeatureConfig = SkeletonFeatureConfig()) -> tuple[NisaFeatures, Accessibility]:
    """Features and Table II accessibility (UNKNOWN with the reason when joints are missing)."""
    features = skeleton_features(sk, up_cam=up_cam, config=config)
    return features, accessibility(features)
