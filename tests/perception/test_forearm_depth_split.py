"""Crossed forearms told apart by depth: the forearm in front and the one behind it (forearm_strips.split_by_depth)."""

import dataclasses

import cv2
import numpy as np

from kinect_io.frames import KINECT_V1_INTRINSICS as K
from woz_console.perception.forearm_strips import split_by_depth, split_crossed
from woz_console.perception.kinect_noise import kinect_edge_threshold_m
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.separation import separate_regions
from woz_console.perception.types import Box, SkinRegion, SkinRegions

CFG = SegmentationConfig()
# (off by default: the synthetic renderer's crossed forearms show no depth step; see its comment)
ON = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation, crossed_depth_split=True))
Z = 1.5
PPM = K.fx / Z


def _strip(p0, p1, half_breadth_m=0.035):
    m = np.zeros((480, 640), np.uint8)
    cv2.line(m, p0, p1, 1, max(1, int(round(2 * half_breadth_m * PPM))))
    return m > 0


def _crossed(front_z=Z - 0.08, back_z=Z, seed=0):
    """Two forearms crossing in an X at the chest: the one in front nearer by a forearm's
    thickness; Kinect-like noise (1 mm) on both."""
    back = _strip((220, 300), (420, 350))
    front = _strip((220, 350), (420, 290))
    depth = np.zeros((480, 640), np.float32)
    depth[back] = back_z
    depth[front] = front_z
    rng = np.random.default_rng(seed)
    depth[back | front] += rng.normal(0.0, 0.001, int((back | front).sum())).astype(np.float32)
    return front, back & ~front, depth


def _thr(z=Z):
    return float(kinect_edge_threshold_m(np.array([z]), CFG.foreground)[0])


def test_the_forearm_in_front_and_both_visible_pieces_of_the_one_behind():
    front, back, depth = _crossed()
    region = front | back
    res = split_by_depth(region, depth, PPM, config=CFG.separation, edge_threshold_m=_thr(),
                         min_piece_px=CFG.table_i.noise_area_m2 * PPM * PPM)
    assert res is not None
    f, b = res
    assert ((f | b) == region).all() and not (f & b).any()
    # the front forearm whole, the one behind on both sides of it (two pieces, one forearm)
    assert (f & front).sum() >= 0.97 * front.sum() and (f & back).sum() <= 0.03 * back.sum()
    assert (b & back).sum() >= 0.9 * back.sum()
    assert b[:, :300].any() and b[:, 340:].any()


def test_no_depth_step_no_depth_split():
    # forearms at one depth (side by side, or the renderer's interpenetrating arms): the strips decide
    front, back, depth = _crossed(front_z=Z, back_z=Z)
    assert split_by_depth(front | back, depth, PPM, config=CFG.separation, edge_threshold_m=_thr(),
                          min_piece_px=CFG.table_i.noise_area_m2 * PPM * PPM) is None
    # and a step under the surface-continuity threshold is one surface
    front, back, depth = _crossed(front_z=Z - 0.5 * _thr(), back_z=Z)
    assert split_by_depth(front | back, depth, PPM, config=CFG.separation, edge_threshold_m=_thr(),
                          min_piece_px=CFG.table_i.noise_area_m2 * PPM * PPM) is None


def test_separate_regions_uses_the_depth_split_for_case_3a_when_on_and_given_depth():
    front, back, depth = _crossed()
    m = front | back
    x, y, w, h = cv2.boundingRect(m.astype(np.uint8))
    region = SkinRegion(m, int(m.sum()), 0.0, 0.9, Z, Box(x, y, x + w, y + h), "crossed_arms")
    with_depth = separate_regions(SkinRegions(m, (region,)), midline_x_px=320.0, depth_m=Z, intrinsics=K,
                                  config=ON, depth_image_m=depth)
    assert any("depth step" in n for n in with_depth.notes)
    arms = [a for a in (with_depth.left_lower_arm, with_depth.right_lower_arm) if a is not None]
    assert len(arms) == 2
    # one of the two lower arms is the front forearm
    assert max((a & front).sum() / front.sum() for a in arms) >= 0.97
    for cfg, d in ((ON, None), (CFG, depth)):  # no depth given, or the option off (the default)
        out = separate_regions(SkinRegions(m, (region,)), midline_x_px=320.0, depth_m=Z, intrinsics=K, config=cfg,
                               depth_image_m=d)
        assert not any("depth step" in n for n in out.notes)


def _stacked(dy_px, slope_px, z=2.0):
    """Two forearms stacked one above the other, touching, offset along their length (a hand
    grasping the other elbow): A runs further image-left, B further image-right."""
    ppm = K.fx / z
    a = np.zeros((480, 640), np.uint8)
    b = np.zeros((480, 640), np.uint8)
    w = int(round(0.07 * ppm))
    cv2.line(a, (200, 300), (360, 300), 1, w)
    cv2.line(b, (260, 300 + dy_px), (420, 300 + dy_px + slope_px), 1, w)
    return a > 0, b > 0, ppm


def test_stacked_forearms_each_keep_their_own_outer_end():
    # Each forearm's extent is measured on the points clearly nearer its own axis, so the end of
    # one forearm beyond the other is not shared between both (the ends decide the sides).
    off = dataclasses.replace(CFG.separation, crossed_extent_margin=0.0)
    worse = 0
    for slope in (6, 12, 20):
        A, B, ppm = _stacked(20, slope)
        only_a, only_b = A & ~B, B & ~A
        a_end, b_end = only_a & (np.arange(640) < 250)[None, :], only_b & (np.arange(640) > 370)[None, :]
        for cfg, check in ((CFG.separation, True), (off, False)):
            p, q = split_crossed(A | B, ppm, config=cfg)
            if (p & only_a).sum() < (q & only_a).sum():
                p, q = q, p
            stray = (q & a_end).sum() + (p & b_end).sum()
            if check:
                assert stray <= 0.02 * (a_end.sum() + b_end.sum()), slope
            elif stray > 0.04 * (a_end.sum() + b_end.sum()):
                worse += 1
    assert worse >= 2  # without the margin the ends were shared (the case this setting fixes)
