"""A seeded synthetic person for trunk tests: the start pose at 1.9 m, then arms crossed in front at 1.6 m."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from kinect_io.body import PartLabel
from kinect_io.synthetic import evaluation_scenarios
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.initialisation import detect_initialisation
from woz_console.perception.segmentation import segment_body_parts
from woz_console.perception.segmentation_config import SegmentationConfig


def crossed_arms_person(config: SegmentationConfig):
    """(initialisation, start frame, crossed-arms frame) of evaluation seed 2's first person:
    another body model than the constructed scenes', initialised on its start pose with config."""
    ev = evaluation_scenarios(seed=2, n_poses=1, per_person=1)
    src = ev.open(realtime=False)
    start = src.read_frame(int(2.0 * ev.scenario.fps))
    crossed = src.read_frame(int(11.5 * ev.scenario.fps))
    init = detect_initialisation(start, extract_foreground(start, config=config), config=config)
    assert init, init
    return init, start, crossed


def arm_in_upper_trunk(frame, init, config: SegmentationConfig) -> tuple[int, float]:
    """(ground-truth upper-arm pixels labelled upper trunk, upper-trunk IoU) of frame segmented
    with config from init."""
    labels = segment_body_parts(frame, initialisation=init, config=config).labels
    gt = frame.ground_truth.labels
    ut = int(PartLabel.UPPER_TRUNK)
    arms = np.isin(gt, [PartLabel.LEFT_UPPER_ARM, PartLabel.RIGHT_UPPER_ARM])
    iou = ((labels == ut) & (gt == ut)).sum() / max(1, ((labels == ut) | (gt == ut)).sum())
    return int((labels[arms] == ut).sum()), float(iou)


def trunk_option_effect(**trunks_change):
    """A TrunkConfig option's effect on the crossed-arms person, off -> on (the option(s) given as
    TrunkConfig fields): ((upper-arm pixels labelled upper trunk, upper-trunk IoU) on the crossed
    frame off and on, the start pose's upper-trunk IoU off and on)."""
    off = SegmentationConfig()
    on = replace(off, trunks=replace(off.trunks, **trunks_change))
    init, start, crossed = crossed_arms_person(off)
    crossed_off, crossed_on = arm_in_upper_trunk(crossed, init, off), arm_in_upper_trunk(crossed, init, on)
    start_off, start_on = arm_in_upper_trunk(start, init, off)[1], arm_in_upper_trunk(start, init, on)[1]
    return crossed_off, crossed_on, start_off, start_on
