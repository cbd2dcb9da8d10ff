"""Case 3a's two-line fit (forearm_strips.split_crossed): each crossed forearm holds one end of the region, so parallel diagonals across both are refused."""

import dataclasses

import numpy as np
import pytest

from kinect_io.body import PART_LABELS
from kinect_io.synthetic import evaluation_scenarios
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.initialisation import detect_initialisation
from woz_console.perception.segmentation import segment_body_parts
from woz_console.perception.segmentation_config import SegmentationConfig

CFG = SegmentationConfig()


@pytest.fixture(scope="module")
def crossed_at_1_5_m():
    """Evaluation seed 5 (a tuning seed): hold 3, arms crossed in front at 1.5 m, the two
    forearms one skin region lying across the body, and its first person's start pose."""
    ev = evaluation_scenarios(seed=5, n_poses=10, per_person=5)
    hold = next(h for h in ev.holds if h.hold_id == 3)
    assert hold.arm_config == "crossed_front"
    src = ev.open(realtime=False)
    start = src.read_frame(int(2.0 * ev.scenario.fps))
    frame = src.read_frame(int(round(0.5 * (hold.t_start_s + hold.t_end_s) * ev.scenario.fps)))
    assert frame.ground_truth.held and frame.ground_truth.hold_id == 3
    init = detect_initialisation(start, extract_foreground(start, config=CFG), config=CFG)
    assert init, init
    return init, frame


def _lower_arm_iou(frame, init, exclusive_min: float) -> tuple[float, float]:
    cfg = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation,
                                                                  crossed_end_exclusive_min=exclusive_min))
    parts = segment_body_parts(frame, initialisation=init, config=cfg)
    out = []
    for name in ("left_lower_arm", "right_lower_arm"):
        lab = int(PART_LABELS[name])
        p, g = parts.labels == lab, frame.ground_truth.labels == lab
        out.append(np.count_nonzero(p & g) / max(1, np.count_nonzero(p | g)))
    return out[0], out[1]


def test_crossed_forearms_are_each_a_forearm_holding_one_end(crossed_at_1_5_m):
    init, frame = crossed_at_1_5_m
    # The fit that best explains the region by two lines is the two parallel diagonals, each
    # holding half of both ends: each "forearm" is half of both, and the sides are a guess.
    off = _lower_arm_iou(frame, init, 0.0)
    assert max(off) < 0.4, off
    # Refused, the forearms come out whole enough and on the right sides.
    on = _lower_arm_iou(frame, init, CFG.separation.crossed_end_exclusive_min)
    assert CFG.separation.crossed_end_exclusive_min > 0
    assert min(on) > 0.5, on
