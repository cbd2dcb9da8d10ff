"""The skeleton baseline (issue #7): frame + our depth foreground -> BlazePose -> 12 joints -> NISA -> Table II.

Two ways to use it, as the paper's comparison did (III-B-1: the same static poses classified by
both methods):
- `SkeletonBaseline.process(frame, foreground)` per frame (the console overlay, the benchmark),
  and `classify_static_pose(...)` at the instants our pipeline reports a static pose (the
  evaluation compares per static pose);
- `static_poses_from_skeletons(skeletons)` standalone on a joints JSONL (Kinect SDK / OpenNI
  exports), with the paper's static-pose rule [II-E] applied to the skeleton's segment boxes.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Iterable, Mapping

import numpy as np

from kinect_io.frames import CameraIntrinsics, RGBDFrame
from woz_console.perception import static_pose as sp
from woz_console.perception.classification_config import StaticPoseConfig
from woz_console.perception.types import (UNKNOWN, Accessibility, Box, EllipsoidModel, Foreground, NisaFeatures,
                                          StaticPose)
from woz_console.skeleton.blazepose import BlazePoseConfig, BlazePoseLandmarker, Landmarks2D, lift_to_skeleton
from woz_console.skeleton.features import CAMERA_UP, SkeletonFeatureConfig, classify_skeleton
from woz_console.skeleton.joints import Skeleton


@dataclass(frozen=True)
class SkeletonBaselineConfig:
    """The baseline's options: BlazePose + lifting, and the joint -> surface geometry."""

    blazepose: BlazePoseConfig = field(default_factory=BlazePoseConfig)
    features: SkeletonFeatureConfig = field(default_factory=SkeletonFeatureConfig)
    # MediaPipe gates its landmarks on the pose-presence score at 0.5 (pose_landmark graphs).
    min_presence: float = 0.5


@dataclass(frozen=True, eq=False)
class SkeletonResult:
    """One frame of the baseline: the landmarks and joints it saw and the level they give.

    accessibility is UNKNOWN with the reason when no person / no pose / joints missing.
    timings_ms: inference_ms (crops + resizes + 1 + refine_passes inferences), lift_ms, features_ms, total_ms.
    """

    t_s: float
    frame_index: int
    skeleton: Skeleton | None
    landmarks: Landmarks2D | None
    crop: tuple[int, int, int] | None  # (x0, y0, side) pixels
    features: NisaFeatures | None
    accessibility: Accessibility
    timings_ms: Mapping[str, float] = field(default_factory=dict)


def _ms(t0: float) -> float:
    return (time.perf_counter() - t0) * 1000.0


class SkeletonBaseline:
    """Runs the BlazePose path on frames; loads the model once (InputError if it is not installed)."""

    def __init__(self, config: SkeletonBaselineConfig = SkeletonBaselineConfig(),
                 landmarker: BlazePoseLandmarker | None = None) -> None:
        self.config = config
        self.landmarker = landmarker if landmarker is not None else BlazePoseLandmarker(config.blazepose)

    def process(self, frame: RGBDFrame, foreground: Foreground, *,
                up_cam: np.ndarray | tuple[float, float, float] | None = None) -> SkeletonResult:
        """One frame. up_cam: the vertical, e.g. our pipeline's Initialisation.up_cam (camera -y if None)."""
        up = np.asarray(CAMERA_UP if up_cam is None else up_cam, float)
        t_all = time.perf_counter()

        def unknown(reason: str, **kw) -> SkeletonResult:
            return SkeletonResult(frame.t_s, frame.index, kw.get("skeleton"), kw.get("landmarks"), kw.get("crop"),
                                  None, Accessibility(UNKNOWN, None, reason), {"total_ms": _ms(t_all)})

        if not foreground.found:
            return unknown(f"no single person: {foreground.reason or 'not found'}")
        t0 = time.perf_counter()
        lm, crop = self.landmarker.detect(frame.rgb, foreground.mask)
        inference_ms = _ms(t0)
        if lm is None:
            return unknown("empty foreground")
        if lm.presence < self.config.min_presence:
            return unknown(f"BlazePose sees no pose in the crop (presence {lm.presence:.2f})", landmarks=lm, crop=crop)
        t0 = time.perf_counter()
        sk = lift_to_skeleton(frame, lm, foreground.mask, self.config.blazepose)
        lift_ms = _ms(t0)
        t0 = time.perf_counter()
        features, acc = classify_skeleton(sk, up_cam=up, config=self.config.features)
        features_ms = _ms(t0)
        timings = {"inference_ms": inference_ms, "lift_ms": lift_ms,
                   "features_ms": features_ms, "total_ms": _ms(t_all)}
        return SkeletonResult(frame.t_s, frame.index, sk, lm, crop, features, acc, timings)

    def classify_static_pose(self, frame: RGBDFrame, foreground: Foreground, pose: StaticPose, *,
                             up_cam: np.ndarray | tuple[float, float, float] | None = None
                             ) -> tuple[StaticPose, SkeletonResult]:
        """The skeleton's reading of one of our static poses, on the frame it was detected on.

        Returns the pose with the skeleton's features and accessibility (same id and times, no
        ellipsoids) so both methods are scored on the same static-pose instants.
        """
        result = self.process(frame, foreground, up_cam=up_cam)
        return skeleton_static_pose(pose, result), result


def skeleton_static_pose(pose: StaticPose, result: SkeletonResult) -> StaticPose:
    """`pose` (ours) re-labelled with the skeleton's features / accessibility (UNKNOWN features if none)."""
    features = result.features if result.features is not None else _unknown_features(result.accessibility.reason)
    return dataclasses.replace(pose, model=EllipsoidModel(parts={}), features=features,
                               accessibility=result.accessibility)


def _unknown_features(reason: str) -> NisaFeatures:
    from woz_console.perception.types import Feature

    f = Feature(UNKNOWN, reason=reason)
    return NisaFeatures(upper_trunk=f, lower_trunk=f, lean=f, arm_left=f, arm_right=f, arms=f)


# --- standalone: static poses from a joints file ------------------------------------------------

# Segment boxes of the skeleton, standing in for the paper's part boxes in the II-E rule.
SEGMENTS: Mapping[str, tuple[str, ...]] = {
    "head": ("head", "shoulder_center"),
    "upper_trunk": ("shoulder_left", "shoulder_right", "spine"),
    "lower_trunk": ("spine", "hip_left", "hip_right"),
    "left_upper_arm": ("shoulder_left", "elbow_left"),
    "right_upper_arm": ("shoulder_right", "elbow_right"),
    "left_lower_arm": ("elbow_left", "hand_left"),
    "right_lower_arm": ("elbow_right", "hand_right"),
}


# Half-width of each segment's body part (m), so a segment's box covers the part's pixels as the
# paper's part boxes do (a box around two joints alone is a line): ANSUR II-rounded radii of the
# head (~0.08), trunk (half its depth ~0.12 seen edge-on, less across), upper arm / forearm.
SEGMENT_HALF_WIDTH_M: Mapping[str, float] = {
    "head": 0.08, "upper_trunk": 0.05, "lower_trunk": 0.05, "left_upper_arm": 0.045, "right_upper_arm": 0.045,
    "left_lower_arm": 0.04, "right_lower_arm": 0.04}


def segment_boxes(sk: Skeleton, intrinsics: CameraIntrinsics = CameraIntrinsics()) -> dict[str, Box | None]:
    """Pixel boxes of the skeleton's segments (joints projected, grown by the part's half-width); None where a joint is missing."""
    boxes: dict[str, Box | None] = {}
    for name, joints in SEGMENTS.items():
        pts = [sk.get(j) for j in joints]
        if any(p is None or p[2] <= 0 for p in pts):
            boxes[name] = None
            continue
        pts_a = np.array(pts, float)
        uv = intrinsics.project(pts_a)
        grow = SEGMENT_HALF_WIDTH_M[name] * intrinsics.fx / float(pts_a[:, 2].mean())
        x0, y0 = np.floor(uv.min(0) - grow).astype(int)
        x1, y1 = np.ceil(uv.max(0) + grow).astype(int) + 1
        boxes[name] = Box(int(x0), int(y0), int(x1), int(y1))
    return boxes


def static_poses_from_skeletons(skeletons: Iterable[Skeleton], *,
                                up_cam: np.ndarray | tuple[float, float, float] = CAMERA_UP,
                                intrinsics: CameraIntrinsics = CameraIntrinsics(),
                                static_config: StaticPoseConfig = StaticPoseConfig(),
                                config: SkeletonFeatureConfig = SkeletonFeatureConfig()) -> list[StaticPose]:
    """Static poses of a skeleton sequence (e.g. read_joints_jsonl), each classified on its detection frame.

    The paper's rule [II-E] (woz_console.perception.static_pose, 2.5 % / 4 s on the source
    clock) runs on the skeleton's segment boxes projected with `intrinsics` (the Kinect v1
    defaults unless the recording says otherwise). Returned poses have t_end set (the last
    skeleton's time for a pose still held at the end) and no ellipsoids.
    """
    state = sp.StaticTrackerState()
    size = (intrinsics.width, intrinsics.height)
    poses: list[StaticPose] = []
    current: StaticPose | None = None
    for sk in skeletons:
        state, upd = sp.update(state, segment_boxes(sk, intrinsics), sk.t_s, image_size=size, config=static_config)
        if upd.ended and current is not None:
            poses.append(dataclasses.replace(current, t_end=upd.t_end))
            current = None
        if upd.detected:
            features, acc = classify_skeleton(sk, up_cam=np.asarray(up_cam, float), config=config)
            current = StaticPose(pose_id=len(poses), t_start=float(upd.t_start), t_detected=float(upd.t_detected),
                                 t_end=None, model=EllipsoidModel(parts={}), features=features,
                                 accessibility=acc, frame_index=sk.frame_index)
    state, upd = sp.finish(state)
    if upd.ended and current is not None:
        poses.append(dataclasses.replace(current, t_end=upd.t_end))
    return poses
