"""Draws the skeleton baseline on the colour feed (bones between the joints) and one line of its level, for the console."""

from __future__ import annotations

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.types import Accessibility
from woz_console.skeleton.baseline import SkeletonResult

# The 12 paper joints joined as the Kinect SDK draws its skeleton (Fig. 4 column v of the paper).
BONES: tuple[tuple[str, str], ...] = (
    ("head", "shoulder_center"), ("shoulder_center", "shoulder_left"), ("shoulder_center", "shoulder_right"),
    ("shoulder_left", "elbow_left"), ("elbow_left", "hand_left"), ("shoulder_right", "elbow_right"),
    ("elbow_right", "hand_right"), ("shoulder_center", "spine"), ("spine", "hip_center"),
    ("hip_center", "hip_left"), ("hip_center", "hip_right"),
)
SKELETON_RGB = (255, 200, 0)  # amber: distinct from every part colour of the paper (red/green/blue/magenta)


def draw_skeleton(rgb: np.ndarray, result: SkeletonResult | None, intrinsics: CameraIntrinsics, *,
                  color: tuple[int, int, int] = SKELETON_RGB) -> np.ndarray:
    """A copy of `rgb` (H, W, 3 uint8) with the result's joints projected and joined; unchanged if none."""
    if result is None or result.skeleton is None or not result.skeleton.joints:
        return rgb
    out = np.ascontiguousarray(rgb).copy()
    joints = result.skeleton.joints
    uv = {name: tuple(int(round(c)) for c in intrinsics.project(np.asarray(p, float)[None])[0])
          for name, p in joints.items() if p[2] > 0}
    for a, b in BONES:
        if a in uv and b in uv:
            cv2.line(out, uv[a], uv[b], color, 2, cv2.LINE_AA)
    for name, p in uv.items():
        cv2.circle(out, p, 4, color, -1, cv2.LINE_AA)
    return out


def level_text(acc: Accessibility | None) -> str:
    """'IV (11)', 'IV (finer ?)', 'UNKNOWN: reason' or '-'."""
    if acc is None:
        return "-"
    if not acc.known:
        return f"UNKNOWN: {acc.reason}" if acc.reason else "UNKNOWN"
    return f"{acc.level} ({acc.finer if acc.finer is not None else 'finer ?'})"
