"""Separation decisions that must not sit on a knife edge: the elbow's neck found at the elbow, clasped forearms away from the head."""

import dataclasses

import cv2
import numpy as np

from kinect_io.frames import KINECT_V1_INTRINSICS as K
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.elbow_trim import trim_upper_arm_skin
from woz_console.perception.region_shapes import _headness
from woz_console.perception.separation import separate_regions
from woz_console.perception.types import Box, SkinRegion, SkinRegions
from stroke_masks import lines as _lines

CFG = SegmentationConfig()
PX_PER_M = K.fx / 2.0  # at 2 m


def _iou(a, b):
    return (a & b).sum() / max(1, (a | b).sum())


def _region(mask, case):
    x, y, w, h = cv2.boundingRect(mask.astype(np.uint8))
    return SkinRegion(mask, int(mask.sum()), 0.0, 0.8, 2.0, Box(x, y, x + w, y + h), case)


def test_the_elbow_neck_is_looked_for_at_the_elbow_not_where_the_region_narrows_most():
    # A forearm hanging at the person's right with the bare upper arm below a short sleeve above
    # its elbow (a notch on both sides), and its hand below a narrow wrist: the wrist is the
    # region's most concave neck. The trim must cut at the elbow whether or not the hand's neck
    # is there, and the same way when the region moves a pixel.
    arm = [((100, 100), (101, 118), 24), ((101, 118), (103, 134), 12), ((103, 134), (130, 220), 16)]
    hand = [((130, 220), (132, 228), 8)]
    for segments in (arm, arm + hand):
        m, parts = _lines((240, 320), *segments)
        if segments is not arm:
            cv2.ellipse(m.view(np.uint8), (134, 242), (13, 17), 0, 0, 360, 1, -1)
        for dx in (0, 1, 2):
            moved = np.roll(m, dx, axis=1)
            kept = trim_upper_arm_skin(moved, 200.0 + dx, PX_PER_M, CFG.separation)
            cut = moved & ~kept
            assert _iou(cut, np.roll(parts[0], dx, axis=1)) > 0.7, (len(segments), dx)
    # The region's best neck (the wrist), checked afterwards for lying at the elbow, cut nothing.
    m, _ = _lines((240, 320), *(arm + hand))
    cv2.ellipse(m.view(np.uint8), (134, 242), (13, 17), 0, 0, 360, 1, -1)
    anywhere = dataclasses.replace(CFG.separation, upper_arm_neck_at_elbow=False)
    assert trim_upper_arm_skin(m, 200.0, PX_PER_M, anywhere) is m


def test_a_faint_elbow_notch_is_not_cut():
    # A straight arm whose upper arm is 2 px wider than its forearm on each side: its elbow
    # "neck" turns inwards ~40 deg together, where pixel noise decides between cut and not
    # (SeparationConfig.upper_arm_min_neck_concavity): the region is kept whole, as the paper
    # keeps a Case 2 region. With that bound at min_neck_concavity it is cut.
    m, _ = _lines((240, 320), ((100, 96), (101, 124), 20), ((103, 132), (136, 226), 16))
    assert trim_upper_arm_skin(m, 200.0, PX_PER_M, CFG.separation) is m
    faint = dataclasses.replace(CFG.separation, upper_arm_min_neck_concavity=0.0)
    assert trim_upper_arm_skin(m, 200.0, PX_PER_M, faint).sum() < m.sum()


def _clasped_v(dx=0, dy=0):
    """Two forearms at 2 m meeting below the chest in a V (hands clasped), and a head above."""
    a, b = (np.zeros((480, 640), np.uint8) for _ in range(2))
    cv2.line(a, (262 + dx, 165 + dy), (318 + dx, 245 + dy), 1, thickness=16)
    cv2.line(b, (378 + dx, 165 + dy), (322 + dx, 245 + dy), 1, thickness=16)
    head = np.zeros((480, 640), np.uint8)
    cv2.ellipse(head, (320, 120), (22, 34), 0, 0, 360, 1, -1)
    return a > 0, b > 0, head > 0


def test_clasped_forearms_near_the_chin_are_two_lower_arms_when_the_head_is_elsewhere():
    # The V passes Table I's head equations but is larger than any head; its pieces lie about
    # 0.35 m from where the head should be (headness ~1.9, at the old threshold of 2), while a
    # head-sized Case 1 region sits at the head. They are the two lower arms, each whole, on
    # every frame of the still pose (moved by a pixel or two).
    expected = (320.0, 125.0)
    for dx, dy in ((0, 0), (1, 0), (0, 1), (2, 1)):
        a, b, head = _clasped_v(dx, dy)
        v = a | b
        assert max(_headness(a, expected, PX_PER_M), _headness(b, expected, PX_PER_M)) < 2.0
        sep = separate_regions(SkinRegions(v | head, (_region(v, "head"), _region(head, "head"))),
                               midline_x_px=320.0, depth_m=2.0, intrinsics=K, config=CFG,
                               expected_head_px=expected)
        assert sep.head is not None and _iou(sep.head, head) > 0.9
        # image left = the person's right
        assert sep.right_lower_arm is not None and _iou(sep.right_lower_arm, a) > 0.9, (dx, dy)
        assert sep.left_lower_arm is not None and _iou(sep.left_lower_arm, b) > 0.9, (dx, dy)
