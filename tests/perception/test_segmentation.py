"""Steps 1-6 composed (segment_body_parts): constructed frames, and seeded synthetic round trips when available."""

import numpy as np
import pytest

from p1_constructed_scene import person_frame
from kinect_io.body import MODEL_PARTS, PART_LABELS, PartLabel
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.initialisation import detect_initialisation
from woz_console.perception.segmentation import PART_NAMES, boxes_from_labels, segment_body_parts
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.types import Box

CFG = SegmentationConfig()


def _iou(a, b):
    return (a & b).sum() / max(1, (a | b).sum())


@pytest.fixture(scope="module")
def init():
    frame, _ = person_frame(dist_m=2.4)
    res = detect_initialisation(frame, extract_foreground(frame, config=CFG), config=CFG)
    assert res, res
    return res


def test_every_part_of_the_start_pose(init):
    frame, truth = person_frame(dist_m=2.4, noise_m=0.002)
    bp = segment_body_parts(frame, initialisation=init, config=CFG)
    assert bp.labels.dtype == np.uint8 and bp.labels.shape == (480, 640)
    assert set(bp.boxes) == set(MODEL_PARTS) | {"lower_body"}
    assert all(bp.boxes[n] is not None for n in PART_NAMES)
    for name in ("head", "upper_trunk", "lower_trunk", "left_lower_arm", "right_lower_arm", "lower_body"):
        v = PART_LABELS[name]
        assert _iou(bp.labels == v, truth == v) > 0.85, name
    assert any("Case 1" in n for n in bp.notes) and any("Case 2" in n for n in bp.notes)
    assert bp.skin is not None and len(bp.skin.regions) == 3


@pytest.mark.parametrize("arms,case", [("crossed", "Case 3a"), ("hand_on_head", "Case 3b")])
def test_touching_skin_regions_are_split(init, arms, case):
    frame, truth = person_frame(arms=arms, dist_m=2.4)
    bp = segment_body_parts(frame, initialisation=init, config=CFG)
    assert any(case in n for n in bp.notes), bp.notes
    assert _iou(bp.labels == PartLabel.HEAD, truth == PartLabel.HEAD) > 0.6  # hair under the hand is arm
    assert _iou(bp.labels == PartLabel.LOWER_TRUNK, truth == PartLabel.LOWER_TRUNK) > 0.85
    lower_arms = np.isin(bp.labels, [PartLabel.LEFT_LOWER_ARM, PartLabel.RIGHT_LOWER_ARM])
    truth_arms = np.isin(truth, [PartLabel.LEFT_LOWER_ARM, PartLabel.RIGHT_LOWER_ARM])
    assert _iou(lower_arms, truth_arms) > 0.7


def test_without_initialisation_only_head_and_lower_arms():
    frame, truth = person_frame(dist_m=2.4)
    bp = segment_body_parts(frame, initialisation=None, config=CFG)
    assert bp.boxes["head"] is not None and bp.boxes["upper_trunk"] is None
    assert any("not initialised" in n for n in bp.notes)


def test_no_single_person_gives_empty_parts_with_the_reason(init):
    frame, _ = person_frame(dist_m=2.0, lateral_m=-0.6, extra_people=((0.7, 2.6),))
    bp = segment_body_parts(frame, initialisation=init, config=CFG)
    assert not bp.labels.any() and all(b is None for b in bp.boxes.values())
    assert "no single person" in bp.notes[0]


def test_boxes_from_labels():
    labels = np.zeros((48, 64), np.uint8)
    labels[5:10, 7:20] = PartLabel.HEAD
    boxes = boxes_from_labels(labels)
    assert boxes["head"] == Box(7, 5, 20, 10) and boxes["upper_trunk"] is None
    assert boxes_from_labels(labels, Box(4, 2, 30, 40))["head"] == Box(7, 5, 20, 10)


# --- seeded synthetic round trips (kinect_io.synthetic, engineer B) -------------------------------

synthetic = pytest.importorskip("kinect_io.synthetic", reason="kinect_io.synthetic not available yet")
