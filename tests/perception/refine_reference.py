"""The foreground's full-resolution refinement written out in plain numpy, for tests of
foreground._refine_full: inside the grown coarse mask, a reading within 1.5 edge steps of the
neighbouring component depth and above the floor, plus the no-reading pixels a 3x3 closing encloses."""

from __future__ import annotations

import cv2
import numpy as np

from woz_console.perception.kinect_noise import kinect_edge_threshold_m


def plain_refine(labels, depth, z_ds, cfg, floor, intr, bbox, label=3):
    """-> (mask over the box grown by one coarse cell, (full-resolution row, column) of its corner)."""
    y0, x0 = max(0, bbox[0] - 1), max(0, bbox[1] - 1)
    y1, x1 = min(labels.shape[0], bbox[2] + 1), min(labels.shape[1], bbox[3] + 1)
    msk = labels[y0:y1, x0:x1] == label
    k3 = np.ones((3, 3), np.uint8)
    up = np.kron(cv2.dilate(msk.astype(np.uint8), k3), np.ones((2, 2), np.uint8)) > 0
    zref = cv2.dilate(np.where(msk, z_ds[y0:y1, x0:x1], 0).astype(np.float32), k3)
    zup = np.kron(zref, np.ones((2, 2), np.float32))
    thr = np.kron(kinect_edge_threshold_m(zref.copy(), cfg) * np.float32(1.5), np.ones((2, 2), np.float32))
    fy0, fx0 = 2 * y0, 2 * x0
    H, W = depth.shape
    up, zup, thr = up[:H - fy0, :W - fx0], zup[:H - fy0, :W - fx0], thr[:H - fy0, :W - fx0]
    d = depth[fy0:fy0 + up.shape[0], fx0:fx0 + up.shape[1]]
    want = up & (d > 0) & (np.abs(d - zup) < thr)
    if floor is not None:
        ray = floor.ray_dot_up((H, W), intr, 1)[fy0:fy0 + d.shape[0], fx0:fx0 + d.shape[1]]
        height = d * ray
        height += floor.camera_height_m
        want &= height > cfg.floor_tol_m
    closed = cv2.morphologyEx(want.astype(np.uint8), cv2.MORPH_CLOSE, k3) > 0
    return want | (closed & (d == 0)), (fy0, fx0)
