"""foreground: the speed paths give the plain computations' pixels (downsampled crops, the full-resolution refinement)."""

from __future__ import annotations

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.foreground import _downsampled_crop, _refine_full
from woz_console.perception.kinect_noise import kinect_edge_threshold_m
from woz_console.perception.mask_views import label_mask
from woz_console.perception.segmentation_config import ForegroundConfig


def test_downsampled_crop_is_the_strided_view():
    rng = np.random.default_rng(0)
    for H, W in ((480, 640), (479, 641), (37, 53)):
        rgb = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
        for ds in (1, 2, 3):
            grid = rgb[::ds, ::ds]
            for _ in range(60):
                y0, x0 = int(rng.integers(0, grid.shape[0])), int(rng.integers(0, grid.shape[1]))
                h = int(rng.integers(1, grid.shape[0] - y0 + 1))
                w = int(rng.integers(1, grid.shape[1] - x0 + 1))
                got = _downsampled_crop(rgb, ds, y0, x0, h, w)
                assert got.flags.c_contiguous
                assert np.array_equal(got, grid[y0:y0 + h, x0:x0 + w]), (H, W, ds, y0, x0, h, w)
    # views cv2 cannot take as they are (BGR flipped to RGB, every other column): numpy's copy
    bgr = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
    for view in (bgr[..., ::-1], bgr[:, ::2], bgr[::-1]):
        assert np.array_equal(_downsampled_crop(view, 2, 3, 4, 10, 12), view[::2, ::2][3:13, 4:16])


def _plain_refine(labels, labs, depth, z_ds, ds, cfg, bbox):
    """_refine_full without a floor, as it was written before the speed work (mask dilated and
    upsampled separately)."""
    H, W = depth.shape
    y0, x0 = max(0, bbox[0] - 1), max(0, bbox[1] - 1)
    y1, x1 = min(labels.shape[0], bbox[2] + 1), min(labels.shape[1], bbox[3] + 1)
    msk = label_mask(labels[y0:y1, x0:x1], labs)
    k3 = np.ones((3, 3), np.uint8)
    sub = cv2.dilate(msk.view(np.uint8), k3)
    zref = cv2.dilate(np.where(msk, z_ds[y0:y1, x0:x1], 0).astype(np.float32), k3)
    thr_ds = kinect_edge_threshold_m(zref, cfg) * 1.5
    up = np.repeat(np.repeat(sub, ds, 0), ds, 1)
    zup = np.repeat(np.repeat(zref, ds, 0), ds, 1)
    thr = np.repeat(np.repeat(thr_ds, ds, 0), ds, 1)
    fy0, fx0 = y0 * ds, x0 * ds
    fy1, fx1 = min(H, fy0 + up.shape[0]), min(W, fx0 + up.shape[1])
    up, zup, thr = up[:fy1 - fy0, :fx1 - fx0], zup[:fy1 - fy0, :fx1 - fx0], thr[:fy1 - fy0, :fx1 - fx0]
    d = depth[fy0:fy1, fx0:fx1]
    keep = (up > 0) & (np.abs(d - zup) < thr) & (d > 0)
    closed = cv2.morphologyEx(keep.astype(np.uint8), cv2.MORPH_CLOSE, k3) > 0
    return keep | (closed & (d == 0)), (fy0, fx0)


def test_refine_full_keeps_the_plain_computations_pixels():
    rng = np.random.default_rng(1)
    cfg = ForegroundConfig()
    intr = CameraIntrinsics(fx=525.0, fy=525.0, cx=319.5, cy=239.5, width=640, height=480)
    for trial in range(12):
        H, W = (480, 640) if trial % 2 == 0 else (477, 639)
        ds = 2
        # a person-like slab at 1.5-3 m with noise, holes (no reading) and a wall behind
        depth = np.full((H, W), 4.0, np.float32)
        y0, x0 = int(rng.integers(0, H // 2)), int(rng.integers(0, W // 2))
        y1, x1 = min(H, y0 + int(rng.integers(60, 300))), min(W, x0 + int(rng.integers(40, 200)))
        depth[y0:y1, x0:x1] = rng.uniform(1.5, 3.0) + rng.normal(0, 0.01, (y1 - y0, x1 - x0))
        depth[rng.random((H, W)) < 0.05] = 0.0
        z_ds = np.ascontiguousarray(depth[::ds, ::ds])
        valid = (z_ds > cfg.min_depth_m) & (z_ds < cfg.max_depth_m)
        inside = np.zeros_like(valid)
        inside[y0 // ds:(y1 + 1) // ds, x0 // ds:(x1 + 1) // ds] = True
        labels = np.where(valid & inside, 3, np.where(valid, 1, 0)).astype(np.int32)
        ys, xs = np.nonzero(labels == 3)
        bbox = (int(ys.min()), int(xs.min()), int(ys.max()) + 1, int(xs.max()) + 1)
        got, at = _refine_full(labels, [3], depth, z_ds, ds, cfg, None, intr, bbox)
        want, at_want = _plain_refine(labels, [3], depth, z_ds, ds, cfg, bbox)
        assert at == at_want and got.dtype == bool
        assert np.array_equal(got, want), trial
        assert 0 < got.sum() < got.size
