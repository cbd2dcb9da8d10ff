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


def test_skin_components_are_the_default_labelling():
    """skin_components' BBDT labelling numbers components as cv2's default does (same labels,
    same stats) on random skin maps: blobs, specks and one-pixel diagonals, at odd offsets."""
    import cv2
    from woz_console.perception.skin_regions import skin_components
    rng = np.random.default_rng(3)
    for trial in range(200):
        m = np.zeros((int(rng.integers(5, 90)), int(rng.integers(5, 90))), np.uint8)
        for _ in range(int(rng.integers(1, 12))):
            c = (int(rng.integers(0, m.shape[1])), int(rng.integers(0, m.shape[0])))
            cv2.ellipse(m, c, (int(rng.integers(0, 9)), int(rng.integers(0, 9))), float(rng.uniform(0, 180)),
                        0, 360, 1, -1)
        m |= (rng.random(m.shape) < rng.uniform(0, 0.3)).astype(np.uint8)
        comps = skin_components(m.astype(bool))
        x, y, w, h = cv2.boundingRect(m)
        if w == 0:
            assert comps.n_labels == 0
            continue
        n, lab, stats, _ = cv2.connectedComponentsWithStats(np.ascontiguousarray(m[y:y + h, x:x + w]),
                                                            connectivity=8)
        assert comps.box == (x, y, w, h) and comps.n_labels == n, trial
        assert np.array_equal(comps.labels, lab) and np.array_equal(comps.stats, stats), trial


def test_region_moments_centroid_is_the_pixels_mean_position_exactly():
    """_headness and _ends take means of pixel positions from integer sums (moments, int sums):
    the same float64 values as numpy's mean of the coordinates."""
    from woz_console.perception.skin_regions import region_shape_moments
    rng = np.random.default_rng(8)
    for trial in range(100):
        m = rng.random((int(rng.integers(1, 200)), int(rng.integers(1, 200)))) < rng.uniform(0.01, 1.0)
        ys, xs = np.nonzero(m)
        n, perim, ecc, mo = region_shape_moments(m)
        assert (n, perim, ecc) == region_shape(m)
        if n == 0:
            assert mo is None
            continue
        assert mo["m10"] / mo["m00"] == xs.mean() and mo["m01"] / mo["m00"] == ys.mean(), trial
        k = max(1, n // 20)
        assert int(xs[:k].sum()) / k == xs[:k].mean() and int(ys[-k:].sum()) / k == ys[-k:].mean()
