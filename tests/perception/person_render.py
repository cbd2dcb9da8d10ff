"""Test helper: a person made of ellipsoids, rendered with ground-truth labels (no synthetic scene needed)."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ellipsoid_render import render, rot_y  # noqa: E402

from kinect_io.body import MODEL_PARTS, PART_LABELS, Ellipsoid, GroundTruth
from kinect_io.frames import CameraIntrinsics, RGBDFrame

UP = np.array([0.0, -1.0, 0.0])
# skin (Cb ~ 105, Cr ~ 150: inside Chai & Ngan's box) on the head and lower arms, clothes elsewhere
COLOURS = {1: (205, 150, 125), 6: (205, 150, 125), 7: (205, 150, 125), 2: (40, 70, 160), 3: (40, 70, 160),
           4: (40, 70, 160), 5: (40, 70, 160), 8: (50, 50, 60)}


def _along(p0, p1, r):
    """Ellipsoid spanning the segment p0-p1 with thickness r."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    x = d / np.linalg.norm(d)
    hint = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([1.0, 0, 0])
    y = np.cross(hint, x)
    y /= np.linalg.norm(y)
    return Ellipsoid((p0 + p1) / 2, np.array([np.linalg.norm(d) / 2, r, r]), np.stack([x, y, np.cross(x, y)], 1))


def person(z=2.0, yaw=0.0, arms="at_sides"):
    """Ellipsoids of a person facing the camera at depth z (camera frame; the person's left = +x)."""
    R = rot_y(-yaw)  # the trunk turns about the vertical; + = toward the person's left

    def P(x, y, dz=0.0):
        return np.array([0, 0, z]) + R @ np.array([x, y, dz])

    trunk_R = R @ np.stack([UP, np.array([1.0, 0, 0]), np.cross(UP, [1.0, 0, 0])], 1)
    parts = {
        "head": Ellipsoid(P(0, -0.62), np.array([0.115, 0.09, 0.08]), trunk_R),
        "upper_trunk": Ellipsoid(P(0, -0.28), np.array([0.22, 0.17, 0.12]), trunk_R),
        "lower_trunk": Ellipsoid(P(0, 0.06), np.array([0.12, 0.16, 0.115]), trunk_R),
        "lower_body": Ellipsoid(P(0, 0.55), np.array([0.42, 0.17, 0.12]), trunk_R),
    }
    for side, s in (("left", 1.0), ("right", -1.0)):
        shoulder, elbow = P(s * 0.2, -0.45), P(s * 0.23, -0.15)
        parts[f"{side}_upper_arm"] = _along(shoulder, elbow, 0.045)
        if arms == "at_sides":
            parts[f"{side}_lower_arm"] = _along(elbow, P(s * 0.24, 0.14), 0.037)
        elif arms == "crossed_front":
            parts[f"{side}_upper_arm"] = _along(shoulder, P(s * 0.22, -0.2, -0.12), 0.045)
            parts[f"{side}_lower_arm"] = _along(P(s * 0.2, -0.2 + 0.04 * s, -0.2), P(-s * 0.1, -0.25 + 0.04 * s, -0.2), 0.037)
    return parts


# The floor under the feet (camera 0.97 m above it, level) and a wall 4.5 m away, label 0.
FLOOR = Ellipsoid(np.array([0.0, 0.97 + 0.02, 3.0]), np.array([6.0, 0.02, 6.0]), np.eye(3))
WALL = Ellipsoid(np.array([0.0, 0.0, 4.5 + 0.02]), np.array([6.0, 3.0, 0.02]), np.eye(3))


def frame(parts, *, t_s, index, rng=None, truth=None):
    intr = CameraIntrinsics()
    # trunks as elliptic cylinders (a torso's cross-section is about constant along it), the rest ellipsoids
    depth, labels = render([(0, FLOOR), (0, WALL)] + [
        (int(PART_LABELS[n]), e, "cylinder" if n.endswith("trunk") else "ellipsoid") for n, e in parts.items()], intr)
    if rng is not None:
        depth = np.where(depth > 0, depth + rng.normal(0, 0.0015, depth.shape) * depth ** 2, 0).astype(np.float32)
    gt = GroundTruth(labels=labels, ellipsoids={n: parts[n] for n in MODEL_PARTS if n in parts},
                     **(truth or dict(upper_trunk="T", lower_trunk="T", lean="upright", arm_left="N", arm_right="N",
                                      arms="N", level="IV", finer=11)),
                     upper_trunk_yaw_deg=0.0, lower_trunk_yaw_deg=0.0, held=True, hold_id=0, pose_name="test",
                     arm_config="test", distance_m=2.0)
    rgb = np.zeros((intr.height, intr.width, 3), np.uint8)
    rgb[:] = (90, 90, 95)
    for label, colour in COLOURS.items():
        rgb[labels == label] = colour
    return RGBDFrame(rgb, depth, t_s, index, intr, gt)
