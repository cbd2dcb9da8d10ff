"""Test helper: ray-cast the visible front surface of ellipsoids into a depth image (pinhole)."""

import numpy as np

from kinect_io.body import Ellipsoid
from kinect_io.frames import CameraIntrinsics


def rot_y(deg):
    a = np.radians(deg)
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def rot_x(deg):
    a = np.radians(deg)
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def render(ellipsoids, intr=CameraIntrinsics(), labels=None):
    """Depth (H, W) float32 and labels (H, W) uint8 of the nearest surface; ellipsoids: [(label, Ellipsoid)]."""
    h, w = intr.height, intr.width
    us, vs = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    d = np.stack([(us - intr.cx) / intr.fx, (vs - intr.cy) / intr.fy, np.ones_like(us)], -1).reshape(-1, 3)
    depth = np.full(h * w, np.inf)
    lab = np.zeros(h * w, np.uint8)
    for item in ellipsoids:
        label, e = item[0], item[1]
        if len(item) > 2 and item[2] == "cylinder":
            t = _cylinder_hits(d, e)
            closer = t < depth
            depth[closer] = t[closer]
            lab[closer] = label
            continue
        M = e.R @ np.diag(1.0 / e.radii_m ** 2) @ e.R.T
        c = e.center_m
        a = np.einsum("ij,jk,ik->i", d, M, d)
        b = -2.0 * d @ (M @ c)
        cc = c @ M @ c - 1.0
        disc = b * b - 4 * a * cc
        hit = disc > 0
        t = np.full(h * w, np.inf)
        t[hit] = (-b[hit] - np.sqrt(disc[hit])) / (2 * a[hit])
        t[t <= 0] = np.inf
        closer = t < depth
        depth[closer] = t[closer]
        lab[closer] = label
    depth[~np.isfinite(depth)] = 0.0
    return depth.reshape(h, w).astype(np.float32), lab.reshape(h, w)


def kinect_noise(depth, rng, sigma_at_1m=0.0015):
    """Axial noise growing with z^2 (Khoshelham & Elberink 2012: ~1.5 mm at 1 m)."""
    noisy = depth + rng.normal(0.0, 1.0, depth.shape) * sigma_at_1m * depth.astype(np.float64) ** 2
    return np.where(depth > 0, noisy, 0.0).astype(np.float32)


def trunk(center, yaw_deg=0.0, pitch_deg=0.0, radii=(0.22, 0.17, 0.12)):
    # axes: long = up (-y cam), breadth = x, depth = z ; yaw about the vertical
    R0 = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]], float).T  # columns: up(-y), x, z
    R0 = np.stack([np.array([0, -1.0, 0]), np.array([1.0, 0, 0]), np.array([0, 0, 1.0])], 1)
    R = rot_y(yaw_deg) @ rot_x(pitch_deg) @ R0
    if np.linalg.det(R) < 0:
        R[:, 2] *= -1
    return Ellipsoid(np.array(center, float), np.array(radii, float), R)


def _cylinder_hits(d, e):
    """Ray parameters of the first hit with an elliptic cylinder: axis = R[:, 0] (half-length
    radii[0]), cross-section semi-axes radii[1], radii[2]; no end caps (inf = no hit)."""
    local_d = d @ e.R  # ray directions in the cylinder frame
    local_o = -e.center_m @ e.R  # camera origin in the cylinder frame
    b1, b2 = e.radii_m[1], e.radii_m[2]
    A = (local_d[:, 1] / b1) ** 2 + (local_d[:, 2] / b2) ** 2
    B = 2 * (local_o[1] * local_d[:, 1] / b1 ** 2 + local_o[2] * local_d[:, 2] / b2 ** 2)
    C = (local_o[1] / b1) ** 2 + (local_o[2] / b2) ** 2 - 1.0
    disc = B * B - 4 * A * C
    t = np.full(len(d), np.inf)
    ok = disc > 0
    t[ok] = (-B[ok] - np.sqrt(disc[ok])) / (2 * A[ok])
    along = local_o[0] + t * local_d[:, 0]
    t[(np.abs(along) > e.radii_m[0]) | (t <= 0)] = np.inf
    return t
