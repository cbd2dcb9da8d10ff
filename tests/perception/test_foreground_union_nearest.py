"""A split person's union nearer than a candidate that passed alone is the person (ForegroundConfig.split_person_before_candidate), but furniture cut by the image's border is not."""

from dataclasses import replace

import numpy as np

from kinect_io.body import PartLabel
from p1_constructed_scene import Scene, person
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig

CFG = SegmentationConfig()
ON = replace(CFG, foreground=replace(CFG.foreground, split_person_before_candidate=True))
OFF = replace(CFG, foreground=replace(CFG.foreground, split_person_before_candidate=False))
H = 1.75
WOOD_RGB = (200, 140, 110)  # inside the skin colour range (a wooden cabinet passes the skin test)


def _truth(sc: Scene) -> np.ndarray:
    return np.isin(sc.labels, [p for p in PartLabel if p != PartLabel.BACKGROUND])


def _split_person_before_a_cabinet():
    """Tuning seed 5 holds 9/10 in small: a person at 2.3 m cut at the waist (no readings across
    it: hands clasped there, seen edge-on), and 1.4 m behind, to the side, a rounded wooden
    cabinet of a person's size that passes every test alone."""
    sc = Scene()
    sc.room(wall_m=4.2)
    d = 2.3
    # the cabinet: 0.6 m wide, 1.8 m tall, bulging 0.12 m (not a plane), wooden (skin-coloured)
    sc.rect(-1.6, -1.0, 0.0, 1.8, d + 1.4, WOOD_RGB, PartLabel.BACKGROUND, round_m=0.12)
    person(sc, dist_m=d, arms="sides")
    truth = _truth(sc)
    v = int(round(sc.project(0.0, 0.60 * H, d)[1]))
    cols = truth.any(axis=0)
    sc.depth[v - 2:v + 2, cols] = 0.0  # (across the person only)
    return sc.frame(noise_m=0.002, seed=3), truth


def test_the_split_person_not_the_cabinet_behind():
    frame, truth = _split_person_before_a_cabinet()
    fg = extract_foreground(frame, config=ON)
    assert fg.found, fg.reason
    assert (fg.mask & truth).sum() > 0.8 * truth.sum()
    assert (fg.mask & ~truth & (frame.depth_m > 0)).sum() < 0.02 * truth.sum()
    assert abs(fg.person_depth_m - 2.3) < 0.1
    # without the rule the cabinet is the foreground (the test can fail)
    off = extract_foreground(frame, config=OFF)
    assert (off.mask & truth).sum() < 0.2 * truth.sum()


def _person_behind_furniture_cut_by_the_border(clear_m: float = 0.0):
    """Session 8's revert in small: a whole person at 3.0 m, and nearer (2.5 m), cut by the
    image's right and lower borders, wooden furniture in two pieces at depths an arm's reach
    apart (a 0.5 m box and a narrow post on it, head-narrow at its top), whose union has a
    person's size, relief, skin and a narrow top."""
    sc = Scene()
    sc.room(wall_m=4.2)
    d = 3.0
    person(sc, dist_m=d, lateral_m=-0.4, arms="sides")
    truth = _truth(sc)
    zf = 2.5
    right = (sc.depth.shape[1] + 10 - sc.intr.cx) * zf / sc.intr.fx - clear_m  # past the right border
    sc.rect(right - 0.55, right, 0.0, 1.0, zf, WOOD_RGB, PartLabel.BACKGROUND, round_m=0.10)
    sc.rect(right - 0.45, right - 0.33, 1.0, 1.45, zf - 0.2, WOOD_RGB, PartLabel.BACKGROUND, round_m=0.04)
    furniture = (sc.rgb == WOOD_RGB).all(axis=2) & (np.abs(sc.depth - zf) < 0.3)
    return sc.frame(noise_m=0.002, seed=4), truth, furniture


def test_furniture_cut_by_the_border_is_not_a_second_person():
    frame, truth, furniture = _person_behind_furniture_cut_by_the_border()
    assert furniture[:, -1].any()  # (the fixture: the furniture touches the right border)
    fg = extract_foreground(frame, config=ON)
    assert fg.found, fg.reason
    assert (fg.mask & truth).sum() > 0.8 * truth.sum()
    assert (fg.mask & furniture).sum() < 0.02 * furniture.sum()


def test_the_same_furniture_clear_of_the_border_would_pass():
    # (what the border rule decides: moved into view, the same union passes every other test
    # and the frame is no single person)
    frame, truth, furniture = _person_behind_furniture_cut_by_the_border(clear_m=0.25)
    assert not furniture[:, -8:].any()
    fg = extract_foreground(frame, config=ON)
    assert not fg.found or (fg.mask & furniture).sum() > 0.5 * furniture.sum()
