"""A person split at the waist by a depth gap is found as the union of both halves, not the skinless furniture standing nearer."""

import numpy as np

from kinect_io.body import PartLabel
from p1_constructed_scene import Scene, person
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig

CFG = SegmentationConfig()
H = 1.75


def test_the_split_person_not_the_nearer_furniture():
    sc = Scene()
    sc.room(wall_m=3.8)
    d = 2.75
    person(sc, dist_m=d, arms="sides")
    # a cabinet nearer than the person, to its side: 0.5 m wide, 1.4 m tall, rounded (not a
    # plane), grey (no skin)
    sc.rect(-1.25, -0.75, 0.0, 1.4, d - 0.15, (128, 128, 128), PartLabel.BACKGROUND, round_m=0.12)
    truth = np.isin(sc.labels, [p for p in PartLabel if p != PartLabel.BACKGROUND])
    # no readings across the waist (forearms and hands across it seen edge-on, a dark belt):
    # neither half is a person on its own (upper body 0.7 m tall, the legs have no skin)
    v = int(round(sc.project(0.0, 0.60 * H, d)[1]))
    sc.depth[v - 2:v + 2] = 0.0
    frame = sc.frame(noise_m=0.002, seed=2)
    fg = extract_foreground(frame, config=CFG)
    assert fg.found, fg.reason
    inter = (fg.mask & truth).sum()
    assert inter > 0.8 * truth.sum()  # both halves
    assert (fg.mask & ~truth & (frame.depth_m > 0)).sum() < 0.02 * truth.sum()  # not the cabinet
