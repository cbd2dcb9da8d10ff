"""Step 4 (paper Table I): N_i, P_i, e_i and the case of each skin region, thresholds projected at its depth."""

import math

import cv2
import numpy as np
import pytest

from p1_constructed_scene import person_frame
from kinect_io.frames import KINECT_V1_INTRINSICS as K
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.skin import detect_skin
from woz_console.perception.skin_regions import classify_skin_regions, region_shape, table_i_case

CFG = SegmentationConfig()


def test_region_shape_parameters():
    m = np.zeros((200, 200), np.uint8)
    cv2.circle(m, (100, 100), 40, 1, -1)
    n, p, e = region_shape(m > 0)
    assert abs(n - math.pi * 40 ** 2) / n < 0.03
    assert 0.85 * 2 * math.pi * 40 < p < 1.05 * 2 * math.pi * 40
    assert e < 0.1
    m[:] = 0
    m[90:100, 20:180] = 1  # 160 x 10 strip: l2/l1 = (10/160)^2
    n, p, e = region_shape(m > 0)
    assert n == 1600 and p == 2 * 160 + 2 * 10 - 4
    assert e == pytest.approx(math.sqrt(1 - (10 / 160) ** 2), abs=1e-3)


def _regions(arms, dist):
    frame, _ = person_frame(arms=arms, dist_m=dist, noise_m=0.002)
    fg = extract_foreground(frame, config=CFG)
    skin = detect_skin(frame, fg, config=CFG)
    return classify_skin_regions(skin, frame.depth_m, frame.intrinsics, config=CFG)


@pytest.mark.parametrize("dist", [1.3, 2.2, 3.4])
def test_cases_of_the_constructed_poses(dist):
    assert sorted(r.case for r in _regions("sides", dist).regions) == ["head", "lower_arm", "lower_arm"]
    assert sorted(r.case for r in _regions("crossed", dist).regions) == ["crossed_arms", "head"]
    assert [r.case for r in _regions("hand_on_head", dist).regions] == ["two_touching"]
    assert [r.case for r in _regions("none", dist).regions] == ["head"]
    assert [r.case for r in _regions("behind", dist).regions] == ["head"]


def _ellipse_px(breadth_m, length_m, z):
    m = np.zeros((480, 640), np.uint8)
    ax = (int(round(breadth_m / 2 * K.fx / z)), int(round(length_m / 2 * K.fy / z)))
    cv2.ellipse(m, (320, 240), ax, 0, 0, 360, 1, -1)
    return region_shape(m > 0)


@pytest.mark.parametrize("z", [1.0, 2.0, 3.5])
def test_thresholds_scale_with_depth(z):
    cfg = CFG.table_i
    face = _ellipse_px(0.14, 0.22, z)
    assert table_i_case(*face, z, K, cfg) == "head"
    # The same face seen at a quarter of the distance is too many pixels for a head there.
    assert table_i_case(*face, z / 4, K, cfg) != "head"
    forearm = _ellipse_px(0.07, 0.42, z)
    assert table_i_case(*forearm, z, K, cfg) == "lower_arm"
    speck = _ellipse_px(0.04, 0.05, z)
    assert table_i_case(*speck, z, K, cfg) == "noise"


def test_case_4_when_nothing_else_fits():
    cfg = CFG.table_i
    z = 2.0
    a = K.fx * K.fy / z ** 2
    # Big (0.11 m^2, between N_CAmax and N_Tmax) but with a perimeter beyond P_Tmax: Case 4.
    assert table_i_case(int(0.11 * a), 5.0 * K.fx / z, 0.8, z, K, cfg) == "all_three"
    # Far bigger than any two parts: Case 4.
    assert table_i_case(int(0.2 * a), 2.0 * K.fx / z, 0.8, z, K, cfg) == "all_three"
    # A region too small to hold three parts never becomes Case 4: two parts, or one.
    assert table_i_case(int(0.06 * a), 0.2 * K.fx / z, 0.5, z, K, cfg) == "two_touching"
    assert table_i_case(int(0.018 * a), 3.0 * K.fx / z, 0.99, z, K, cfg) == "lower_arm"


def test_config_orderings_the_paper_requires():
    c = CFG.table_i
    assert c.noise_area_m2 < c.head_area_min_m2 < c.head_area_max_m2 < c.crossed_area_max_m2 < c.touching_area_max_m2
    assert c.lower_arm_perimeter_min_m < c.head_perimeter_min_m  # eq. (5)
    assert c.lower_arm_perimeter_max_m > c.head_perimeter_max_m  # eq. (5)
    assert 0 < c.head_eccentricity_max < c.crossed_eccentricity_max < 1
