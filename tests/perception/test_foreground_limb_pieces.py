"""A hand cut off the forearm at the wrist (no readings there), smaller than the speck floor, is still the person's (ForegroundConfig.limb_piece_min_area_m2)."""

from dataclasses import replace

import numpy as np
import pytest

from kinect_io.body import PartLabel
from p1_constructed_scene import Scene, forearm_line, person
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig

CFG = SegmentationConfig()
# (the rule's value whatever the default: see ForegroundConfig.limb_piece_min_area_m2)
ON = replace(CFG, foreground=replace(CFG.foreground, limb_piece_min_area_m2=0.0014))
OFF = replace(CFG, foreground=replace(CFG.foreground, limb_piece_min_area_m2=0.0))
H = 1.75


def _hand_below_a_gap(dist_m: float, beside_px: int = 0):
    """A frontal person with the arms at the sides and, below the left lower arm's end, a hand
    7 px wide and 0.10 H long (a hand: 0.108 H) behind a 3-row stretch with no readings (beside_px: moved that far
    sideways, away from the arm). -> (frame, hand mask)."""
    sc = Scene()
    sc.room(wall_m=3.6)
    person(sc, dist_m=dist_m, arms="sides")
    xs, tip = forearm_line(H)  # the left forearm's centre line and hand tip (person(), arms="sides")
    u, v0 = (int(round(c)) for c in sc.project(xs, tip, dist_m))
    v1 = int(round(sc.project(xs, tip - 0.10 * H, dist_m)[1]))
    u += beside_px
    hand = np.zeros(sc.depth.shape, bool)
    hand[v0 + 4:v1, u - 3:u + 4] = True
    sc._paint(hand, dist_m - 0.01, (200, 140, 110), PartLabel.LEFT_LOWER_ARM)
    gap = np.zeros_like(hand)
    gap[v0 - 1:v0 + 4, u - 3:u + 4] = True
    sc.depth[gap & ~hand] = 0.0  # the wrist's readings lost
    return sc.frame(noise_m=0.002, seed=5), hand


@pytest.mark.parametrize("dist_m", [2.3, 3.0])
def test_a_hand_cut_off_at_the_wrist_is_kept(dist_m):
    frame, hand = _hand_below_a_gap(dist_m)
    fg = extract_foreground(frame, config=ON)
    assert fg.found, fg.reason
    assert fg.mask[hand].mean() > 0.8
    # without the rule the piece is a speck and is lost (the test can fail)
    assert extract_foreground(frame, config=OFF).mask[hand].mean() < 0.2


def test_a_piece_not_touching_the_person_stays_out():
    frame, hand = _hand_below_a_gap(2.3, beside_px=30)
    fg = extract_foreground(frame, config=ON)
    assert fg.found, fg.reason
    assert fg.mask[hand].mean() < 0.2
