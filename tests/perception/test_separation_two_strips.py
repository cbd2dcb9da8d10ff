"""Separation with a hand at the chin: two forearms in one Case 3b piece are two parts (one forearm with its hand is one), and the sides of a hand raised beside the face."""

import dataclasses

import cv2
import numpy as np

from kinect_io.frames import KINECT_V1_INTRINSICS as K
from woz_console.perception.delaunay_split import RectCache
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.region_shapes import _two_strips
from woz_console.perception.separation import separate_regions
from woz_console.perception.types import Box, SkinRegion, SkinRegions
from stroke_masks import lines as _lines

CFG = SegmentationConfig()
PX_PER_M = K.fx / 2.0  # at 2 m (~292 px/m: a 0.08 m forearm is ~23 px broad)


def _px(m):
    return int(round(m * PX_PER_M))


def test_two_forearms_in_one_piece_are_two_strips_one_forearm_with_its_hand_is_not():
    # A hand at the chin whose forearm runs down to an elbow resting on the other forearm, which
    # lies across under it (0.30 m and 0.35 m of forearm, 0.07 m broad): two strips.
    f = _px(0.07)
    two, _ = _lines((300, 400), ((150, 40), (230, 40 + _px(0.28)), f),
                    ((230 - _px(0.35), 40 + _px(0.30)), (240, 40 + _px(0.30)), f))
    assert _two_strips(two, PX_PER_M, CFG.separation, RectCache())
    # One forearm (0.25 m) with its hand bent at the wrist (0.19 m from wrist to fingertips, a
    # 1.75 m person's: a 0.10 m line with round 0.045 m caps, at 60 deg; a hand's 0.09 m
    # breadth): the hand is no second forearm.
    one, _ = _lines((300, 400), ((100, 200), (100 + _px(0.25), 200), f),
                    ((100 + _px(0.25), 200), (100 + _px(0.25) + _px(0.05), 200 - _px(0.087)), _px(0.09)))
    assert not _two_strips(one, PX_PER_M, CFG.separation, RectCache())
    # One forearm with the short bare upper arm below a sleeve at its elbow (0.12 m).
    ua, _ = _lines((300, 400), ((100, 100), (100 + _px(0.28), 100), f),
                   ((100 + _px(0.28), 100), (100 + _px(0.28), 100 + _px(0.12)), _px(0.09)))
    assert not _two_strips(ua, PX_PER_M, CFG.separation, RectCache())
    off = dataclasses.replace(CFG.separation, case_4_second_strip_min_m=0.6)
    assert not _two_strips(two, PX_PER_M, off, RectCache())


def _region(mask, case, z=2.0):
    x, y, w, h = cv2.boundingRect(mask.astype(np.uint8))
    return SkinRegion(mask, int(mask.sum()), 0.0, 0.8, z, Box(x, y, x + w, y + h), case)


def test_a_hand_raised_beside_the_face_without_touching_it_still_sides_both_forearms():
    # Hand to chin on the other arm at 2 m, the person's left hand (image right) a skin region
    # of its own 0.05 m from the face: its forearm runs down to the elbow beside the chest; the
    # right forearm lies across under that elbow, its hand a little beyond it. "The more lateral
    # end is the elbow" takes that hand for the right forearm's elbow -- both on the image right.
    mid = 200.0
    f = _px(0.07)
    face = np.zeros((300, 400), bool)
    cv2.ellipse(face.view(np.uint8), (int(mid), 60), (_px(0.07), _px(0.11)), 0, 0, 360, 1, -1)
    elbow = (int(mid + _px(0.22)), 60 + _px(0.40))
    hand_x = int(mid + _px(0.07) + _px(0.05) + f // 2)
    raised, _ = _lines((300, 400), ((hand_x, 60), elbow, f))
    raised &= ~face
    across, _ = _lines((300, 400), ((int(mid - _px(0.10)), elbow[1] + f), (elbow[0] + _px(0.05), elbow[1] + f), f))
    across &= ~raised
    skin = face | raised | across
    regions = SkinRegions(skin, (_region(face, "head"), _region(raised, "lower_arm"), _region(across, "lower_arm")))

    def sides(cfg):
        s = separate_regions(regions, midline_x_px=mid, depth_m=2.0, intrinsics=K, config=cfg,
                             expected_head_px=(mid, 60.0))
        return s.left_lower_arm, s.right_lower_arm

    left, right = sides(CFG)
    assert left is not None and right is not None
    assert (left & raised).sum() > 0.9 * raised.sum() and (right & across).sum() > 0.9 * across.sum()
    # The session-6 gap (0.02 m, the cut between face and hand only) swaps them.
    touching = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation, hand_at_head_gap_m=0.02))
    left, right = sides(touching)
    assert (left & across).sum() > 0.9 * across.sum() and (right & raised).sum() > 0.9 * raised.sum()
