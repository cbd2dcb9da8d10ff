"""BlazePose landmarks on a depth-foreground crop, lifted to 3D with the registered depth -> Skeleton.

The landmark model runs on a square crop around the person taken from our own depth
foreground, so MediaPipe's person-detector model is not needed. Needs the optional
`skeleton` extra (ai-edge-litert) and the model fetched at install time by
scripts/fetch_blazepose.py.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import cv2
import numpy as np

from kinect_io.errors import InputError
from kinect_io.frames import RGBDFrame
from woz_console.skeleton.joints import Skeleton
from woz_console.skeleton.model_files import model_path

# pose_landmark_full.tflite, as MediaPipe's own graphs drive it (mediapipe/modules/pose_landmark/
# pose_landmark_by_roi_cpu.pbtxt and tensors_to_pose_landmarks_and_segmentation.pbtxt): input
# 1x256x256x3 float32 RGB in [0, 1]; output "Identity" 1x195 = 39 landmarks x (x, y, z,
# visibility, presence) with x, y in pixels of the 256x256 input, visibility and presence as
# logits (MediaPipe applies a sigmoid); the first 33 are the pose landmarks, the rest auxiliary
# (ROI tracking). "Identity_1" 1x1 is the pose-presence score, already a probability (MediaPipe
# thresholds it at 0.5 without an activation). Checked on this machine on a real and a
# synthetic frame (tests/skeleton/test_blazepose_inference.py).
INPUT_SIZE = 256
N_LANDMARKS = 33
N_MODEL_LANDMARKS = 39

# BlazePose topology (MediaPipe Pose docs): the indices we use. Left/right are the person's.
LM = {"nose": 0, "ear_left": 7, "ear_right": 8, "shoulder_left": 11, "shoulder_right": 12,
      "elbow_left": 13, "elbow_right": 14, "wrist_left": 15, "wrist_right": 16, "pinky_left": 17,
      "pinky_right": 18, "index_left": 19, "index_right": 20, "hip_left": 23, "hip_right": 24}


@dataclass(frozen=True)
class BlazePoseConfig:
    """Options of the BlazePose baseline (ours; issue #7)."""

    crop_margin: float = 0.15  # fraction of the foreground box added on each side
    depth_window_px: int = 5  # half-size of the window for the robust depth median
    min_visibility: float = 0.5  # landmarks below this (sigmoid of the model's logit) are dropped
    spine_fraction: float = 0.35  # Kinect SDK "Spine" sits about a third of the way up hip->shoulder centre
    # A landmark lifted with the depth lands on the body's visible surface; the features want
    # joint centres (as the Kinect SDK reports them: Shotton et al. 2011 push their surface
    # proposals back by a learned offset, 0.039 m). Each joint is pushed back along its viewing
    # ray by the depth of the body from the surface seen at that pixel to the joint centre
    # (ANSUR II means, Gordon et al. 2014): head = half the head length (~0.19 m, the face is
    # seen); shoulder = the deltoid/upper-arm radius (biceps circumference ~0.30 m); elbow =
    # forearm radius at the elbow (~0.27 m circumference); hand = half the hand thickness
    # (~0.03 m); hip = half the lower trunk's depth at the hip joints (the pelvis front is seen;
    # waist/buttock depth ~0.20-0.24 m). Checked against the true ellipsoids of synthetic frames.
    # The hidden-by-the-trunk rule (lift_to_skeleton): the trunk's front-to-back depth (ANSUR II
    # chest depth ~0.24 m, as features.SkeletonFeatureConfig) and how far in front of the torso
    # surface a reading must be to count as an occluder in front (a forearm is ~0.08 m thick).
    trunk_depth_m: float = 0.24
    occluder_min_m: float = 0.04
    surface_to_centre_m: Mapping[str, float] = field(default_factory=lambda: {
        "head": 0.09, "shoulder": 0.045, "elbow": 0.035, "hand": 0.015, "hip": 0.10})
    num_threads: int = 1
    # Second inference on the model's own ROI (MediaPipe's tracking step: its auxiliary keypoints,
    # box scaled 1.25, pose_landmarks_to_roi.pbtxt), and that scale.
    refine_passes: int = 1
    roi_scale: float = 1.25


@dataclass(frozen=True, eq=False)
class Landmarks2D:
    """Model output mapped to image pixels: xy_px (33, 2), visibility (33,) in 0..1, presence score.

    aux_xy_px: (2, 2) MediaPipe's auxiliary ROI keypoints (body centre, a point at the body's
    scale), from which its tracker crops the next frame.
    """

    xy_px: np.ndarray
    visibility: np.ndarray
    presence: float
    aux_xy_px: np.ndarray | None = None


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-x))


class BlazePoseLandmarker:
    """Loads pose_landmark_full.tflite once; `landmarks(rgb, box)` runs one inference."""

    def __init__(self, config: BlazePoseConfig = BlazePoseConfig(), path=None) -> None:
        try:
            from ai_edge_litert.interpreter import Interpreter
        except ImportError:
            raise InputError("the skeleton baseline needs the optional extra: pip install -e '.[skeleton]'") from None
        path = model_path() if path is None else path
        if not path.is_file():
            raise InputError(f"{path}: BlazePose model missing; run `python scripts/fetch_blazepose.py` (install time)")
        self.config = config
        self._interpreter = Interpreter(model_path=str(path), num_threads=config.num_threads)
        self._interpreter.allocate_tensors()
        self._input = self._interpreter.get_input_details()[0]["index"]
        outputs = {tuple(d["shape"]): d["index"] for d in self._interpreter.get_output_details()}
        try:
            self._out_landmarks = outputs[(1, N_MODEL_LANDMARKS * 5)]
            self._out_presence = outputs[(1, 1)]
        except KeyError:
            raise InputError(f"{path}: not the pose_landmark_full model this code expects (outputs "
                             f"{sorted(outputs)}); re-run scripts/fetch_blazepose.py") from None

    def square_crop(self, mask: np.ndarray) -> tuple[int, int, int] | None:
        """(x0, y0, side) of a square around the foreground mask, with margin; None if empty."""
        ys, xs = np.nonzero(mask)
        if xs.size == 0:
            return None
        x0, x1, y0, y1 = xs.min(), xs.max() + 1, ys.min(), ys.max() + 1
        side = int(max(x1 - x0, y1 - y0) * (1 + 2 * self.config.crop_margin))
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        return int(cx - side / 2), int(cy - side / 2), max(side, 8)

    def landmarks(self, rgb: np.ndarray, crop: tuple[int, int, int]) -> Landmarks2D:
        x0, y0, side = crop
        h, w = rgb.shape[:2]
        # Pad so a crop that leaves the image keeps its aspect (the model expects a square).
        pad = max(0, -x0, -y0, x0 + side - w, y0 + side - h)
        src = cv2.copyMakeBorder(rgb, pad, pad, pad, pad, cv2.BORDER_CONSTANT) if pad else rgb
        patch = src[y0 + pad:y0 + pad + side, x0 + pad:x0 + pad + side]
        inp = cv2.resize(patch, (INPUT_SIZE, INPUT_SIZE), interpolation=cv2.INTER_AREA)
        self._interpreter.set_tensor(self._input, (inp.astype(np.float32) / 255.0)[None])
        self._interpreter.invoke()
        raw = self._interpreter.get_tensor(self._out_landmarks).reshape(N_MODEL_LANDMARKS, 5)
        presence = float(self._interpreter.get_tensor(self._out_presence).reshape(()))
        scale = side / INPUT_SIZE
        xy = np.stack([raw[:, 0] * scale + x0, raw[:, 1] * scale + y0], axis=1)
        return Landmarks2D(xy[:N_LANDMARKS], _sigmoid(raw[:N_LANDMARKS, 3]), presence,
                           xy[N_LANDMARKS:N_LANDMARKS + 2])

    def roi_from_landmarks(self, lm: Landmarks2D) -> tuple[int, int, int] | None:
        """MediaPipe's tracking ROI from the auxiliary keypoints (pose_landmarks_to_roi.pbtxt):
        centre = aux 0, side = 2 |aux 1 - aux 0| x 1.25, square (its rotation is not applied)."""
        if lm.aux_xy_px is None:
            return None
        c, s = lm.aux_xy_px
        side = int(round(2.0 * float(np.linalg.norm(s - c)) * self.config.roi_scale))
        if side < 16:
            return None
        return int(round(c[0] - side / 2)), int(round(c[1] - side / 2)), side

    def detect(self, rgb: np.ndarray, mask: np.ndarray) -> tuple[Landmarks2D | None, tuple[int, int, int] | None]:
        """Crop around the foreground, infer; then `refine_passes` times re-crop at the model's own
        ROI and infer again (what MediaPipe's tracker does from one frame to the next)."""
        crop = self.square_crop(mask)
        if crop is None:
            return None, None
        lm = self.landmarks(rgb, crop)
        for _ in range(self.config.refine_passes):
            roi = self.roi_from_landmarks(lm) if lm.presence >= 0.5 else None
            if roi is None:
                break
            refined = self.landmarks(rgb, roi)
            if refined.presence < lm.presence:
                break  # the model is surer on the foreground crop: keep it
            crop, lm = roi, refined
        return lm, crop


def _depth_at(depth_m: np.ndarray, mask: np.ndarray, u: float, v: float, r: int) -> float:
    """Robust depth at (u, v): median of valid foreground depths in a (2r+1)^2 window, 0 if none.

    A hand in front of the body fills the window only partly: the median then mixes hand and
    chest depths and the hand is lifted onto (or just in front of) the chest surface — which
    is why the paper's skeleton, and this one, miss arms touching the body.
    """
    h, w = depth_m.shape
    ui, vi = int(round(u)), int(round(v))
    if not (0 <= ui < w and 0 <= vi < h):
        return 0.0
    win = depth_m[max(0, vi - r):vi + r + 1, max(0, ui - r):ui + r + 1]
    sel = mask[max(0, vi - r):vi + r + 1, max(0, ui - r):ui + r + 1] & (win > 0)
    values = win[sel]
    return float(np.median(values)) if values.size else 0.0


def _torso_polygon(landmarks: Landmarks2D, min_visibility: float) -> np.ndarray | None:
    """(4, 2) image polygon shoulder L, shoulder R, hip R, hip L, or None unless all four are visible."""
    idx = [LM["shoulder_left"], LM["shoulder_right"], LM["hip_right"], LM["hip_left"]]
    if float(landmarks.visibility[idx].min()) < min_visibility:
        return None
    sl, sr, hr, hl = landmarks.xy_px[idx].astype(np.float64)
    # The trunk's silhouette reaches below the hip joints (0.53 H) to the crotch (~0.47 H),
    # about a fifth of the shoulder-hip length (Drillis & Contini heights, 0.818 H shoulders).
    hr = hr + 0.2 * (hr - sr)
    hl = hl + 0.2 * (hl - sl)
    return np.stack([sl, sr, hr, hl])


def _torso_depth(depth_m: np.ndarray, mask: np.ndarray, polygon: np.ndarray) -> float:
    """Median foreground depth inside the torso polygon (its visible front surface), 0 if none."""
    inside = np.zeros(depth_m.shape, np.uint8)
    cv2.fillConvexPoly(inside, np.round(polygon).astype(np.int32), 1)
    values = depth_m[(inside > 0) & mask & (depth_m > 0)]
    return float(np.median(values)) if values.size else 0.0


def lift_to_skeleton(frame: RGBDFrame, landmarks: Landmarks2D, foreground: np.ndarray,
                     config: BlazePoseConfig = BlazePoseConfig()) -> Skeleton:
    """2D landmarks + registered depth -> the paper's 12 joints in the camera frame (metres).

    Trunk joints (head, shoulders, hips) need the model's visibility >= min_visibility. Arm
    joints are lifted whatever their visibility (the model still places an occluded hand; its
    visibility says whether it is seen, not where it is), with one rule (ours): an arm joint
    the model calls hidden that lies over the torso, where the depth is not clearly in front of
    the torso surface (nothing is occluding it from the front), is hidden *by* the trunk —
    it is placed behind the trunk's back surface. Without this a hand behind the back would be
    lifted onto the chest surface and read as in front.
    """
    r = config.depth_window_px
    points: dict[str, np.ndarray] = {}
    conf: dict[str, float] = {}
    polygon = _torso_polygon(landmarks, config.min_visibility)
    torso_z = _torso_depth(frame.depth_m, foreground, polygon) if polygon is not None else 0.0

    def lift(name: str, indices: list[int], *, arm: bool = False) -> None:
        vis = float(landmarks.visibility[indices].mean())
        if vis < config.min_visibility and not arm:
            return
        u, v = landmarks.xy_px[indices].mean(axis=0)
        z = _depth_at(frame.depth_m, foreground, u, v, r)
        if z <= 0:  # just off the silhouette (a landmark on the outline): a wider window
            z = _depth_at(frame.depth_m, foreground, u, v, 3 * r)
        hidden_by_trunk = (arm and vis < config.min_visibility and torso_z > 0
                           and cv2.pointPolygonTest(polygon.astype(np.float32), (float(u), float(v)), False) >= 0
                           and not (0 < z < torso_z - config.occluder_min_m))
        if hidden_by_trunk:
            z_centre = torso_z + config.trunk_depth_m + config.surface_to_centre_m.get(name.split("_")[0], 0.0)
            points[name] = frame.intrinsics.backproject(np.array(u), np.array(v), np.array(z_centre)).reshape(3)
            conf[name] = vis
            return
        if z <= 0:
            return
        surface = frame.intrinsics.backproject(np.array(u), np.array(v), np.array(z)).reshape(3)
        ray = surface / np.linalg.norm(surface)
        points[name] = surface + config.surface_to_centre_m.get(name.split("_")[0], 0.0) * ray
        conf[name] = vis

    lift("head", [LM["ear_left"], LM["ear_right"], LM["nose"]])
    for side in ("left", "right"):
        lift(f"shoulder_{side}", [LM[f"shoulder_{side}"]])
        lift(f"hip_{side}", [LM[f"hip_{side}"]])
        lift(f"elbow_{side}", [LM[f"elbow_{side}"]], arm=True)
        lift(f"hand_{side}", [LM[f"wrist_{side}"], LM[f"index_{side}"], LM[f"pinky_{side}"]], arm=True)
    if "shoulder_left" in points and "shoulder_right" in points:
        points["shoulder_center"] = (points["shoulder_left"] + points["shoulder_right"]) / 2
    if "hip_left" in points and "hip_right" in points:
        points["hip_center"] = (points["hip_left"] + points["hip_right"]) / 2
    if "shoulder_center" in points and "hip_center" in points:
        f = config.spine_fraction
        points["spine"] = points["hip_center"] + f * (points["shoulder_center"] - points["hip_center"])
    return Skeleton(frame.t_s, frame.index, points, conf, source="blazepose")
