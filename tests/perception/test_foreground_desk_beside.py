"""A desk beside the person, touched by their hand, is not attached to them (ForegroundConfig.attach_within_person_size)."""

from dataclasses import replace

import pytest

from kinect_io.body import PartLabel
from p1_constructed_scene import Scene, forearm_line, person
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig

CFG = SegmentationConfig()
H = 1.75
DESK_RGB = (60, 45, 35)


def _person_beside_a_desk(dist_m: float) -> Scene:
    """Tuning seed 11 hold 10 in small: the person's hanging left hand touches, in the image and
    within a few cm in depth, the front of a desk 1.3 m wide standing beside them (0.45 m^2:
    smaller than a wall), from one sleeve's half-width off the forearm's centre line out to the
    side, 0.40-0.75 m above the floor, 0.08 m behind the hand."""
    sc = Scene()
    sc.room(wall_m=4.2)
    person(sc, dist_m=dist_m, stature_m=H, lateral_m=-0.3, arms="sides")
    xs, _ = forearm_line(H, -0.3, "left")
    x0 = xs + 0.03 * H
    sc.rect(x0, x0 + 1.3, 0.40, 0.75, dist_m + 0.08, DESK_RGB, PartLabel.BACKGROUND)
    return sc


@pytest.mark.parametrize("dist_m", [2.4, 3.3])
def test_a_desk_touched_by_the_hand_stays_out_of_the_person(dist_m):
    sc = _person_beside_a_desk(dist_m)
    frame = sc.frame(noise_m=0.002, seed=4)
    fg = extract_foreground(frame, config=CFG)
    assert fg.found, fg.reason
    width_m = fg.person_boxes[0].width * dist_m / frame.intrinsics.fx
    assert width_m < 0.6, width_m  # the person's breadth with the arms hanging (~0.45 m), no desk
    person_px = sc.labels > 0
    assert (fg.mask & ~person_px).sum() < 0.03 * person_px.sum()


def test_without_the_size_bound_the_desk_is_attached():
    """(so the test above can fail): attached, the desk made the person's box 1.6 m wide."""
    frame = _person_beside_a_desk(3.3).frame(noise_m=0.002, seed=4)
    off = replace(CFG, foreground=replace(CFG.foreground, attach_within_person_size=False))
    fg = extract_foreground(frame, config=off)
    assert fg.found and fg.person_boxes[0].width * 3.3 / frame.intrinsics.fx > 1.2
