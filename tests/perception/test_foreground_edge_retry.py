"""A person joined to the background by one pair of readings within the edge threshold is found at the tighter retry threshold (ForegroundConfig.edge_retry_sigmas)."""

from dataclasses import replace

import numpy as np

from kinect_io.body import PartLabel
from p1_constructed_scene import Scene, person
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig

CFG = SegmentationConfig()
H = 1.75


def _person_touching_a_ramp(d: float = 3.0):
    """A person at d m and, against their side, a board sloping back to the wall: it starts
    9 cm behind the person's flank (under 3 x (sigma + step) = 0.12 m at 3 m, over 2 x = 0.08 m)
    and reaches the wall in steps far below either threshold."""
    sc = Scene()
    sc.room(wall_m=3.6)
    person(sc, dist_m=d, arms="sides")
    truth = sc.labels > 0
    v0 = int(round(sc.project(0.0, 1.0, d)[1]))
    v1 = int(round(sc.project(0.0, 0.3, d)[1]))
    rows = slice(v0, v1)
    right = int(np.nonzero(truth[rows].any(axis=0))[0].max()) + 1  # the first column past the person
    u1 = int(round(sc.project(1.2, 0.5, d)[0]))
    ramp = np.zeros(truth.shape, bool)
    ramp[rows, right:u1] = True
    z = np.broadcast_to(np.linspace(d + 0.09, 3.6, u1 - right, dtype=np.float32)[None, :], (v1 - v0, u1 - right))
    zz = np.zeros(truth.shape, np.float32)
    zz[rows, right:u1] = z
    sc._paint(ramp, zz, (120, 120, 120), PartLabel.BACKGROUND)
    return sc.frame(noise_m=0.0005, seed=4), truth


def test_a_person_joined_to_the_wall_through_one_edge_is_found_at_the_retry():
    frame, truth = _person_touching_a_ramp()
    fg = extract_foreground(frame, config=CFG)
    assert fg.found, fg.reason
    iou = (fg.mask & truth).sum() / (fg.mask | truth).sum()
    assert iou > 0.85
    # without the retry the person is part of the background's component (the test can fail)
    off = replace(CFG, foreground=replace(CFG.foreground, edge_retry_sigmas=0.0))
    assert not extract_foreground(frame, config=off).found
