"""Draws the skeleton baseline on the colour feed (bones between the joints) and one line of its level, for the console."""

from __future__ import annotations

import html

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.types import Accessibility, StaticPose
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


def skeleton_html(view, our_pose: StaticPose | None) -> str:
    """The console's line beside our level: the skeleton's level now, and on our last static pose.

    view: a live.SkeletonView (duck-typed: enabled, latest, pose_levels, error).
    """
    if view is None or not view.enabled:
        return f"<small>skeleton baseline off{': ' + html.escape(view.error) if view is not None and view.error else ''}</small>"
    now = level_text(view.latest.accessibility if view.latest is not None else None)
    parts = [f"<b>Skeleton (BlazePose)</b> now: {html.escape(now)}"]
    if our_pose is not None:
        theirs = view.pose_levels.get(our_pose.pose_id)
        ours = level_text(our_pose.accessibility)
        agree = theirs is not None and theirs.level == our_pose.accessibility.level and theirs.finer == our_pose.accessibility.finer
        mark = "" if theirs is None else (" ✓ agree" if agree else " ✗ disagree")
        parts.append(f"static pose #{our_pose.pose_id}: skeleton {html.escape(level_text(theirs))} "
                     f"vs ours {html.escape(ours)}{mark}")
    return "<small>" + "<br>".join(parts) + "</small>"
