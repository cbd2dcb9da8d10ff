"""Separation with a hand at the chin: two forearms in one Case 3b piece are two parts, one forearm with its hand is one."""

import dataclasses

import cv2
import numpy as np

from kinect_io.frames import KINECT_V1_INTRINSICS as K
from woz_console.perception.delaunay_split import RectCache
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.separation import _two_strips

CFG = SegmentationConfig()
PX_PER_M = K.fx / 2.0  # at 2 m (~292 px/m: a 0.08 m forearm is ~23 px broad)


def _lines(shape, *segments):
    """(mask, [one mask per segment]) of thick lines ((x0, y0), (x1, y1), thickness)."""
    out, parts = np.zeros(shape, np.uint8), []
    for p0, p1, t in segments:
        p = np.zeros(shape, np.uint8)
        cv2.line(p, p0, p1, 1, thickness=t)
        parts.append(p > 0)
        out |= p
    return out > 0, parts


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
