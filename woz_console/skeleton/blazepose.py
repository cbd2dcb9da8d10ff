"""BlazePose landmarks on a depth-foreground crop, lifted to 3D with the registered depth -> Skeleton.

The landmark model runs on a square crop around the person taken from our own depth
foreground, so MediaPipe's person-detector model is not needed. Needs the optional
`skeleton` extra (ai-edge-litert) and the model fetched at install time by
scripts/fetch_blazepose.py.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.errors import InputError
from kinect_io.frames import RGBDFrame
from woz_console.skeleton.joints import Skeleton
from woz_console.skeleton.model_files import model_path

INPUT_SIZE = 256  # pose_landmark_full.tflite: 1x256x256x3 float32 in [0, 1]
N_LANDMARKS = 33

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
    num_threads: int = 1


@dataclass(frozen=True, eq=False)
class Landmarks2D:
    """Model output mapped to image pixels: xy_px (33, 2), visibility (33,) in 0..1, presence score."""

    xy_px: np.ndarray
    visibility: np.ndarray
    presence: float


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
        self._out_landmarks = outputs[(1, N_LANDMARKS * 5)]
        self._out_presence = outputs[(1, 1)]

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
        raw = self._interpreter.get_tensor(self._out_landmarks).reshape(N_LANDMARKS, 5)
        presence = float(_sigmoid(self._interpreter.get_tensor(self._out_presence).reshape(())))
        scale = side / INPUT_SIZE
        xy = np.stack([raw[:, 0] * scale + x0, raw[:, 1] * scale + y0], axis=1)
        return Landmarks2D(xy, _sigmoid(raw[:, 3]), presence)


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


def lift_to_skeleton(frame: RGBDFrame, landmarks: Landmarks2D, foreground: np.ndarray,
                     config: BlazePoseConfig = BlazePoseConfig()) -> Skeleton:
    """2D landmarks + registered depth -> the paper's 12 joints in the camera frame (metres)."""
    r = config.depth_window_px
    points: dict[str, np.ndarray] = {}
    conf: dict[str, float] = {}

    def lift(name: str, indices: list[int]) -> None:
        vis = landmarks.visibility[indices]
        if float(vis.mean()) < config.min_visibility:
            return
        u, v = landmarks.xy_px[indices].mean(axis=0)
        z = _depth_at(frame.depth_m, foreground, u, v, r)
        if z <= 0:
            return
        points[name] = frame.intrinsics.backproject(np.array(u), np.array(v), np.array(z)).reshape(3)
        conf[name] = float(vis.mean())

    lift("head", [LM["ear_left"], LM["ear_right"], LM["nose"]])
    for side in ("left", "right"):
        lift(f"shoulder_{side}", [LM[f"shoulder_{side}"]])
        lift(f"elbow_{side}", [LM[f"elbow_{side}"]])
        lift(f"hand_{side}", [LM[f"wrist_{side}"], LM[f"index_{side}"], LM[f"pinky_{side}"]])
        lift(f"hip_{side}", [LM[f"hip_{side}"]])
    if "shoulder_left" in points and "shoulder_right" in points:
        points["shoulder_center"] = (points["shoulder_left"] + points["shoulder_right"]) / 2
    if "hip_left" in points and "hip_right" in points:
        points["hip_center"] = (points["hip_left"] + points["hip_right"]) / 2
    if "shoulder_center" in points and "hip_center" in points:
        f = config.spine_fraction
        points["spine"] = points["hip_center"] + f * (points["shoulder_center"] - points["hip_center"])
    return Skeleton(frame.t_s, frame.index, points, conf, source="blazepose")
