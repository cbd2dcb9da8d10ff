"""Step 5: a Case 3b region no bigger than a head at the head position is the head (face + neck), not a head and a forearm."""

import dataclasses

import cv2
import numpy as np

from kinect_io.frames import KINECT_V1_INTRINSICS as K
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.separation import separate_regions
from woz_console.perception.types import Box, SkinRegion, SkinRegions

CFG = SegmentationConfig()
Z = 1.7
PPM = K.fx / Z


def _px(m: float) -> int:
    return int(round(m * PPM))


def _face_and_neck() -> tuple[np.ndarray, tuple[float, float]]:
    """A 0.16 x 0.24 m face on a 0.12 m broad, 0.12 m long neck (0.36 m in all, head bowed)."""
    m = np.zeros((480, 640), np.uint8)
    cx, cy = 320, 150
    cv2.ellipse(m, (cx, cy), (_px(0.08), _px(0.12)), 0, 0, 360, 1, -1)
    top = cy + _px(0.10)
    cv2.rectangle(m, (cx - _px(0.06), top), (cx + _px(0.06), top + _px(0.14)), 1, -1)
    return m > 0, (float(cx), float(cy + _px(0.03)))


def _separate(mask, head_px, config=CFG):
    region = SkinRegion(mask, int(mask.sum()), 0.0, 0.91, Z, Box(0, 0, 640, 480), "two_touching")
    return separate_regions(SkinRegions(mask, (region,)), midline_x_px=320.0, depth_m=Z, intrinsics=K,
                            config=config, expected_head_px=head_px)


def test_head_sized_case_3b_region_at_the_head_is_the_head():
    mask, head_px = _face_and_neck()
    sep = _separate(mask, head_px)
    assert sep.head is not None and (sep.head == mask).all()
    assert sep.left_lower_arm is None and sep.right_lower_arm is None
    assert any("no bigger than a head" in n for n in sep.notes)
    # Without the rule, the chin's neck cuts it and the face or the neck becomes a "lower arm".
    off = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation, head_sized_3b_is_head=False))
    sep = _separate(mask, head_px, off)
    assert sep.left_lower_arm is not None or sep.right_lower_arm is not None


def test_face_with_a_forearm_raised_to_the_chin_is_still_split():
    mask, head_px = _face_and_neck()
    arm = np.zeros_like(mask, np.uint8)
    # hand at the chin, the forearm down and out to the elbow beside the chest (0.35 m)
    chin = (320 + _px(0.03), 150 + _px(0.12))
    cv2.line(arm, chin, (320 - _px(0.20), chin[1] + _px(0.28)), 1, thickness=_px(0.07))
    mask = mask | (arm > 0)
    sep = _separate(mask, head_px)
    assert not any("no bigger than a head" in n for n in sep.notes)
    assert sep.head is not None
    lower = sep.right_lower_arm if sep.right_lower_arm is not None else sep.left_lower_arm
    assert lower is not None
    assert (lower & (arm > 0)).sum() > 0.6 * lower.sum()


def test_a_head_sized_region_away_from_the_head_position_is_not_taken_as_the_head():
    mask, head_px = _face_and_neck()
    sep = _separate(mask, (head_px[0] + _px(0.4), head_px[1] + _px(0.5)))
    assert not any("no bigger than a head" in n for n in sep.notes)


def test_case_1_region_with_a_forearm_at_the_temple_is_traced_by_rows():
    # A hand at the temple, the forearm out level to the elbow (hand on head, Fig. 4b): face +
    # forearm one region larger than a head. The face is traced by rows from the forehead; the
    # forearm beside it is the one lower arm.
    face = np.zeros((480, 640), np.uint8)
    cx, cy = 320, 150
    cv2.ellipse(face, (cx, cy), (_px(0.075), _px(0.12)), 0, 0, 360, 1, -1)
    # the neck below the chin, past where the trace ends (as far below the expected head as the
    # forehead is above it): still the head's
    neck = np.zeros_like(face)
    cv2.rectangle(neck, (cx - _px(0.05), cy + _px(0.10)), (cx + _px(0.05), cy + _px(0.18)), 1, -1)
    face |= neck
    arm = np.zeros_like(face)
    y = cy - _px(0.05)
    cv2.line(arm, (cx - _px(0.06), y), (cx - _px(0.30), y + _px(0.02)), 1, thickness=_px(0.07))
    arm_only = (arm > 0) & (face == 0)
    mask = (face > 0) | (arm > 0)
    region = SkinRegion(mask, int(mask.sum()), 0.0, 0.8, Z, Box(0, 0, 640, 480), "head")
    sep = separate_regions(SkinRegions(mask, (region,)), midline_x_px=float(cx), depth_m=Z, intrinsics=K,
                           config=CFG, expected_head_px=(float(cx), float(cy)))
    assert "head traced by rows, 1 lower arm" in sep.notes
    iou = lambda a, b: (a & b).sum() / max(1, (a | b).sum())  # noqa: E731
    assert iou(sep.head, face > 0) > 0.85
    assert sep.head[cy + _px(0.13):cy + _px(0.18)][neck[cy + _px(0.13):cy + _px(0.18)] > 0].all()
    assert sep.right_lower_arm is not None and sep.left_lower_arm is None  # image left = person's right
    assert iou(sep.right_lower_arm, arm_only) > 0.85
