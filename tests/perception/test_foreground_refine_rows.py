"""foreground._refine_full's shortcuts (the floor's height tested only on rows that can reach it, the
no-reading test only where a threshold could admit one) keep the plain rule's pixels."""

from __future__ import annotations

import dataclasses

import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.floor_plane import FloorPlane
from woz_console.perception.foreground import _refine_full, _rows_near_floor
from woz_console.perception.segmentation_config import ForegroundConfig

from refine_reference import plain_refine

INTR = CameraIntrinsics(fx=262.5, fy=262.5, cx=159.5, cy=119.5, width=320, height=240)


def _scene(seed: int, floor: FloorPlane):
    """A person-like slab standing on a tilted floor 2.6-3.4 m out, noise and no-reading holes."""
    rng = np.random.default_rng(seed)
    H, W = 240, 320
    v, u = np.mgrid[0:H, 0:W].astype(np.float64)
    ray = np.stack([(u - INTR.cx) / INTR.fx, (v - INTR.cy) / INTR.fy, np.ones_like(u)], axis=-1)
    # the floor's depth along each ray (where it is seen: rays pointing down)
    down = ray @ np.asarray(floor.up_cam)
    with np.errstate(divide="ignore", invalid="ignore"):
        z_floor = np.where(down < -1e-3, -floor.camera_height_m / down, 0.0)
    depth = np.where((z_floor > 0) & (z_floor < 3.8), z_floor, 3.8).astype(np.float32)
    zp = rng.uniform(2.6, 3.4)
    x0, x1 = int(rng.integers(60, 140)), int(rng.integers(180, 260))
    person = (z_floor == 0) | (z_floor > zp)  # the slab down to where it stands on the floor
    person[:, :x0] = False
    person[:, x1:] = False
    person[:int(rng.integers(5, 60)), :] = False
    depth[person] = zp
    depth += rng.normal(0, 0.004, depth.shape).astype(np.float32)
    depth[rng.random(depth.shape) < 0.05] = 0.0
    z_ds = np.ascontiguousarray(depth[::2, ::2])
    labels = np.where(person[::2, ::2] & (z_ds > 0), 3, 1).astype(np.int32)
    ys, xs = np.nonzero(labels == 3)
    return depth, z_ds, labels, (int(ys.min()), int(xs.min()), int(ys.max()) + 1, int(xs.max()) + 1)


def test_refine_keeps_the_plain_rules_pixels_on_a_tilted_floor():
    cfg = ForegroundConfig()
    cut = 0
    for seed in range(6):
        tilt = np.radians(3.0 * (seed - 2))
        up = (float(np.sin(tilt)) * 0.3, -float(np.cos(tilt)), float(np.sin(tilt)))
        n = np.asarray(up) / np.linalg.norm(up)
        floor = FloorPlane(tuple(float(x) for x in n), 0.9 + 0.05 * seed, 100)
        depth, z_ds, labels, bbox = _scene(seed, floor)
        got, at = _refine_full(labels, [3], depth, z_ds, 2, cfg, floor, INTR, bbox)
        want, at_want = plain_refine(labels, depth, z_ds, cfg, floor, INTR, bbox)
        assert at == at_want and np.array_equal(got, want), seed
        no_floor, _ = plain_refine(labels, depth, z_ds, cfg, None, INTR, bbox)
        cut += int((no_floor & ~want).sum())
    assert cut > 100  # (the floor's height did cut pixels next to the feet)


def test_rows_left_out_are_those_no_reading_can_bring_near_the_floor():
    cfg = ForegroundConfig()
    floor = FloorPlane((0.0, -1.0, 0.0), 1.2, 100)
    ray = floor.ray_dot_up((240, 320), INTR, 1)
    r0, r1 = _rows_near_floor(ray, 3.0, floor, cfg)
    # a reading at 3 m is within 6 cm (+ the margin) of the floor from the row whose ray drops
    # (1.2 - 0.07) / 3 m per metre on
    v_first = INTR.cy + (1.2 - 0.07) / 3.0 * INTR.fy
    assert abs(r0 - v_first) <= 1 and r1 == 240
    assert _rows_near_floor(ray, 0.5, floor, cfg) is None  # nothing that near reaches the floor


def test_refine_tests_no_readings_where_a_threshold_could_admit_one():
    # thresholds above the nearest depth (a wide edge_min_m): a no-reading pixel next to a
    # reading nearer than the threshold would pass |d - zref| < thr without the d > 0 test
    cfg = dataclasses.replace(ForegroundConfig(), min_depth_m=0.05, edge_min_m=0.5)
    rng = np.random.default_rng(0)
    depth = np.full((240, 320), 3.5, np.float32)
    depth[40:200, 100:220] = rng.uniform(0.2, 0.4, (160, 120)).astype(np.float32)
    depth[rng.random(depth.shape) < 0.1] = 0.0
    z_ds = np.ascontiguousarray(depth[::2, ::2])
    labels = np.where((z_ds > 0) & (z_ds < 1.0), 3, 1).astype(np.int32)
    bbox = (20, 50, 100, 110)
    got, _ = _refine_full(labels, [3], depth, z_ds, 2, cfg, None, INTR, bbox)
    want, _ = plain_refine(labels, depth, z_ds, cfg, None, INTR, bbox)
    assert np.array_equal(got, want)
    assert (got & (depth[38:202, 98:222] == 0)).any()  # (enclosed holes are kept: the closing ran)
