"""Far out (3.5 m) a hand's piece under limb_piece_min_area_m2 is still the person's when it is half the edge-on strip the grid's edge test leaves at that depth (ForegroundConfig.limb_piece_strip_fraction); a speck is not."""

from dataclasses import replace

import numpy as np
import pytest

from kinect_io.body import PartLabel
from kinect_io.frames import KINECT_V1_INTRINSICS as K
from p1_constructed_scene import Scene, forearm_line, person
from woz_console.perception.foreground import _limb_piece_min_area_m2, extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig

CFG = SegmentationConfig()
# the session-8 rule: 0.0014 m^2 at every depth (a thickness that leaves it the least) and >= 8 cells
OLD = replace(CFG, foreground=replace(CFG.foreground, limb_piece_hand_thickness_m=1.0, limb_piece_min_cells=8))
H = 1.75


def _hand_piece_below_a_gap(dist_m: float, width_px: int, length_px: int):
    """A frontal person with the arms at the sides and, below the left forearm's end behind 5
    rows with no readings, a hand piece width_px x length_px. -> (frame, piece mask)."""
    sc = Scene()
    sc.room(wall_m=3.9)
    person(sc, dist_m=dist_m, arms="sides")
    xs, tip = forearm_line(H)  # the left forearm's centre line and hand tip (person(), arms="sides")
    u, v0 = (int(round(c)) for c in sc.project(xs, tip, dist_m))
    u -= u % 2  # (on the grid's cells)
    v0 -= v0 % 2
    piece = np.zeros(sc.depth.shape, bool)
    piece[v0 + 4:v0 + 4 + length_px, u:u + width_px] = True
    sc._paint(piece, dist_m - 0.01, (200, 140, 110), PartLabel.LEFT_LOWER_ARM)
    gap = np.zeros_like(piece)
    gap[v0 - 1:v0 + 4, u - 4:u + 5] = True
    sc.depth[gap & ~piece] = 0.0  # the wrist's readings lost
    return sc.frame(noise_m=0.0, seed=5), piece


def test_the_least_piece_shrinks_with_the_edge_tests_cell():
    fg = CFG.foreground
    near = _limb_piece_min_area_m2(2.0, fg, K, 2)
    far = _limb_piece_min_area_m2(3.5, fg, K, 2)
    assert near == pytest.approx(fg.limb_piece_min_area_m2)  # nearer: the session-7 rule
    # at 3.5 m: half of 0.19 m x (0.03 m - 2 cells of 2 x 3.5 / fx)
    assert far == pytest.approx(0.5 * 0.19 * (0.03 - 2 * 2 * 3.5 / K.fx), rel=1e-6)
    assert _limb_piece_min_area_m2(4.5, fg, K, 2) == 0.0  # (then only limb_piece_min_cells)


def test_a_far_hand_piece_is_kept():
    frame, piece = _hand_piece_below_a_gap(3.5, width_px=6, length_px=16)
    fg = extract_foreground(frame, config=CFG)
    assert fg.found, fg.reason
    assert fg.mask[piece].mean() > 0.8
    # the session-8 rule drops it (the test can fail)
    old = extract_foreground(frame, config=OLD)
    assert old.found, old.reason
    assert old.mask[piece].mean() < 0.2


def test_a_far_speck_is_not():
    frame, piece = _hand_piece_below_a_gap(3.5, width_px=6, length_px=4)
    fg = extract_foreground(frame, config=CFG)
    assert fg.found, fg.reason
    assert fg.mask[piece].mean() < 0.2
