"""Step 6 (paper II-D-2): trunks between shoulders/waist/hips along up_cam, lower body, upper arms by side."""

import numpy as np
import pytest

from p1_constructed_scene import person_frame
from kinect_io.body import PartLabel
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.initialisation import detect_initialisation
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.separation import HeadAndLowerArms, separate_regions
from woz_console.perception.skin import detect_skin
from woz_console.perception.skin_regions import classify_skin_regions
from woz_console.perception.trunks import body_geometry, segment_trunks
from woz_console.perception.types import Box

CFG = SegmentationConfig()


def _iou(a, b):
    return (a & b).sum() / max(1, (a | b).sum())


@pytest.fixture(scope="module")
def init():
    frame, _ = person_frame(dist_m=2.5)
    res = detect_initialisation(frame, extract_foreground(frame, config=CFG), config=CFG)
    assert res, res
    return res


def _labels(frame, init):
    fg = extract_foreground(frame, config=CFG)
    regions = classify_skin_regions(detect_skin(frame, fg, config=CFG), frame.depth_m, frame.intrinsics, config=CFG)
    sep = separate_regions(regions, midline_x_px=320.0, depth_m=fg.person_depth_m, intrinsics=frame.intrinsics,
                           config=CFG)
    return segment_trunks(frame, fg.mask, sep, init, config=CFG)


@pytest.mark.parametrize("dist", [1.8, 3.2])
def test_parts_of_a_person_with_arms_at_the_sides(init, dist):
    frame, truth = person_frame(dist_m=dist, noise_m=0.002)
    labels, notes = _labels(frame, init)
    for part in (PartLabel.HEAD, PartLabel.UPPER_TRUNK, PartLabel.LOWER_TRUNK, PartLabel.LOWER_BODY):
        assert _iou(labels == part, truth == part) > 0.8, (part.name, notes)
    for part in (PartLabel.LEFT_UPPER_ARM, PartLabel.RIGHT_UPPER_ARM):
        assert _iou(labels == part, truth == part) > 0.6, part.name
    # the person's left upper arm is on the image's right
    assert np.nonzero(labels == PartLabel.LEFT_UPPER_ARM)[1].mean() > 320


def test_heights_follow_the_initialisation_when_the_person_moves(init):
    # Initialised at 2.5 m, segmented at 1.6 m: heights along up_cam do not depend on distance.
    frame, truth = person_frame(dist_m=1.6)
    labels, _ = _labels(frame, init)
    assert _iou(labels == PartLabel.LOWER_TRUNK, truth == PartLabel.LOWER_TRUNK) > 0.85


def test_shoulders_from_initialisation_without_a_head(init):
    frame, truth = person_frame(dist_m=2.5)
    fg = extract_foreground(frame, config=CFG)
    labels, notes = segment_trunks(frame, fg.mask, HeadAndLowerArms(None, None, None), init, config=CFG)
    assert any("shoulders from initialisation" in n for n in notes)
    assert _iou(labels == PartLabel.UPPER_TRUNK, truth == PartLabel.UPPER_TRUNK) > 0.8


def test_body_geometry_heights_and_lateral():
    frame, _ = person_frame(dist_m=2.0)
    geo = body_geometry(frame, Box(0, 0, 640, 480), (0.0, -1.0, 0.0))
    # A pixel at the principal point row has height 0 (camera height) and lateral 0 at cx.
    assert abs(geo.heights_m[240, 320]) < 0.01
    assert geo.lateral_m[300, 340] > 0 > geo.lateral_m[300, 300]  # on the trunk


def test_lower_body_is_the_legs_not_hand_rims_or_specks():
    # Thin non-skin rims of hands hanging below the hips and specks made the lower body's box
    # jump between frames (static poses never held); only the legs' bulk counts.
    from woz_console.perception.segmentation_config import TrunkConfig
    from woz_console.perception.trunks import _legs

    low = np.zeros((120, 200), bool)
    low[40:120, 70:130] = True  # the legs
    low[30:110, 40:42] = True  # a 2 px rim beside a hanging hand
    low[10:13, 180:183] = True  # a speck
    legs = _legs(low, TrunkConfig())
    ys, xs = np.nonzero(legs)
    assert xs.min() == 70 and xs.max() == 129 and ys.min() == 40
    assert not _legs(np.zeros_like(low), TrunkConfig()).any()
