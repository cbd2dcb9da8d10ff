"""Step 6 (paper II-D-2): trunks between shoulders/waist/hips along up_cam, lower body, upper arms by side."""

import numpy as np
import pytest

from chest_grid import curved_chest
from p1_constructed_scene import person_frame
from kinect_io.body import PartLabel
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.initialisation import detect_initialisation
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.separation import HeadAndLowerArms, separate_regions
from woz_console.perception.skin import detect_skin
from woz_console.perception.skin_regions import classify_skin_regions
from woz_console.perception.body_geometry import body_geometry
from woz_console.perception.trunks import segment_trunks
from woz_console.perception.types import Box

CFG = SegmentationConfig()


def _iou(a, b):
    return (a & b).sum() / max(1, (a | b).sum())


@pytest.fixture(scope="module")
def init():
    frame, _ = person_frame(dist_m=2.5)
    res = detect_initialisation(frame, extract_foreground(frame, config=CFG), config=CFG)
    assert res, res
    return res


def _labels(frame, init):
    fg = extract_foreground(frame, config=CFG)
    regions = classify_skin_regions(detect_skin(frame, fg, config=CFG), frame.depth_m, frame.intrinsics, config=CFG)
    sep = separate_regions(regions, midline_x_px=320.0, depth_m=fg.person_depth_m, intrinsics=frame.intrinsics,
                           config=CFG)
    return segment_trunks(frame, fg.mask, sep, init, config=CFG)


@pytest.mark.parametrize("dist", [1.8, 3.2])
def test_parts_of_a_person_with_arms_at_the_sides(init, dist):
    frame, truth = person_frame(dist_m=dist, noise_m=0.002)
    labels, notes = _labels(frame, init)
    for part in (PartLabel.HEAD, PartLabel.UPPER_TRUNK, PartLabel.LOWER_TRUNK, PartLabel.LOWER_BODY):
        assert _iou(labels == part, truth == part) > 0.8, (part.name, notes)
    for part in (PartLabel.LEFT_UPPER_ARM, PartLabel.RIGHT_UPPER_ARM):
        assert _iou(labels == part, truth == part) > 0.6, part.name
    # the person's left upper arm is on the image's right
    assert np.nonzero(labels == PartLabel.LEFT_UPPER_ARM)[1].mean() > 320


def test_heights_follow_the_initialisation_when_the_person_moves(init):
    # Initialised at 2.5 m, segmented at 1.6 m: heights along up_cam do not depend on distance.
    frame, truth = person_frame(dist_m=1.6)
    labels, _ = _labels(frame, init)
    assert _iou(labels == PartLabel.LOWER_TRUNK, truth == PartLabel.LOWER_TRUNK) > 0.85


def test_shoulders_from_initialisation_without_a_head(init):
    frame, truth = person_frame(dist_m=2.5)
    fg = extract_foreground(frame, config=CFG)
    labels, notes = segment_trunks(frame, fg.mask, HeadAndLowerArms(None, None, None), init, config=CFG)
    assert any("shoulders from initialisation" in n for n in notes)
    assert _iou(labels == PartLabel.UPPER_TRUNK, truth == PartLabel.UPPER_TRUNK) > 0.8


def test_body_geometry_heights_and_lateral():
    frame, _ = person_frame(dist_m=2.0)
    geo = body_geometry(frame, Box(0, 0, 640, 480), (0.0, -1.0, 0.0))
    # A pixel at the principal point row has height 0 (camera height) and lateral 0 at cx.
    assert abs(geo.heights_m[240, 320]) < 0.01
    assert geo.lateral_m[300, 340] > 0 > geo.lateral_m[300, 300]  # on the trunk


def test_lower_body_is_the_legs_not_hand_rims_or_specks():
    # Thin non-skin rims of hands hanging below the hips and specks made the lower body's box
    # jump between frames (static poses never held); only the legs' bulk counts.
    from woz_console.perception.segmentation_config import TrunkConfig
    from woz_console.perception.trunks import _legs

    low = np.zeros((120, 200), bool)
    low[40:120, 70:130] = True  # the legs
    low[30:110, 40:42] = True  # a 2 px rim beside a hanging hand
    low[10:13, 180:183] = True  # a speck
    legs = _legs(low, TrunkConfig())
    ys, xs = np.nonzero(legs)
    assert xs.min() == 70 and xs.max() == 129 and ys.min() == 40
    assert not _legs(np.zeros_like(low), TrunkConfig()).any()


def test_points_in_front_of_the_chest_surface_are_not_trunk():
    # A curved chest (turned 25 deg: depth slopes across it) with a forearm-thick bar lying
    # 8 cm in front of it: the bar is flagged, the chest is not (the fit trims one side only).
    from woz_console.perception.segmentation_config import TrunkConfig
    from woz_console.perception.trunk_front import _in_front_of_surface

    lat = np.linspace(-0.16, 0.16, 120)[None, :] * np.ones((150, 1))
    hts = np.linspace(0.45, 0.0, 150)[:, None] * np.ones((1, 120))
    chest = 2.0 + 0.12 * (1.0 - np.sqrt(np.clip(1.0 - (lat / 0.17) ** 2, 0.0, 1.0))) + np.tan(np.radians(25)) * lat
    rng = np.random.default_rng(5)
    depth = chest + rng.normal(0.0, 0.004, chest.shape)
    bar = (np.abs(hts - 0.18 - 0.5 * lat) < 0.04) & (lat > -0.12)
    depth[bar] = chest[bar] - 0.08
    trunk = np.ones(lat.shape, bool)
    front = _in_front_of_surface(trunk, hts.astype(np.float32), lat.astype(np.float32),
                                 depth.astype(np.float32), TrunkConfig())
    assert front[bar].mean() > 0.95
    assert front[~bar].mean() < 0.01
    # no bar: nothing is in front of a smooth turned chest
    clean = _in_front_of_surface(trunk, hts.astype(np.float32), lat.astype(np.float32),
                                 (chest + rng.normal(0.0, 0.004, chest.shape)).astype(np.float32), TrunkConfig())
    assert clean.mean() < 0.005


@pytest.fixture(scope="module")
def synthetic_person():
    # A seeded synthetic person (another body model than the constructed one): start pose at
    # 1.9 m, then arms crossed in front at 1.6 m.
    from seeded_crossed_person import crossed_arms_person

    return crossed_arms_person(CFG)


def _segment(frame, init):
    from woz_console.perception.segmentation import segment_body_parts

    return segment_body_parts(frame, initialisation=init, config=CFG).labels


def test_hanging_upper_arms_are_not_swallowed_by_the_upper_trunk(synthetic_person):
    # Session 1 widened the upper trunk by 20 % "for turning" and took its midline from the
    # band's median: the hanging upper arms joined the trunk unevenly (start pose yaw ~10 deg).
    init, start, _ = synthetic_person
    labels, gt = _segment(start, init), start.ground_truth.labels
    assert _iou(labels == PartLabel.UPPER_TRUNK, gt == PartLabel.UPPER_TRUNK) > 0.9
    for part in (PartLabel.LEFT_UPPER_ARM, PartLabel.RIGHT_UPPER_ARM):
        assert _iou(labels == part, gt == part) > 0.7, part.name
    arms = np.isin(gt, [PartLabel.LEFT_UPPER_ARM, PartLabel.RIGHT_UPPER_ARM])
    assert (labels[arms] == PartLabel.UPPER_TRUNK).mean() < 0.1


def test_arms_crossed_in_front_are_mostly_not_upper_trunk(synthetic_person):
    init, _, crossed = synthetic_person
    assert crossed.ground_truth.arm_config == "crossed_front"
    labels, gt = _segment(crossed, init), crossed.ground_truth.labels
    arms = np.isin(gt, [PartLabel.LEFT_UPPER_ARM, PartLabel.RIGHT_UPPER_ARM])
    assert (labels[arms] == PartLabel.UPPER_TRUNK).mean() < 0.5  # session 1: 0.69
    assert _iou(labels == PartLabel.UPPER_TRUNK, gt == PartLabel.UPPER_TRUNK) > 0.7


def test_partial_sort_quantiles_are_numpys_to_the_bit():
    # segment_trunks' percentiles/medians skip np.percentile's overhead; the labels must not
    # change, so the numbers (and their dtypes, which decide later comparisons) must be numpy's.
    from woz_console.perception.partial_sort import np_median, np_percentile

    rng = np.random.default_rng(3)
    for _ in range(400):
        n = int(rng.integers(1, 3000))
        x = (rng.normal(size=n) * rng.uniform(0.01, 3.0)).astype(rng.choice([np.float32, np.float64]))
        if rng.random() < 0.3:
            x = np.round(x, 1)  # ties
        for q in (0.0, 2.0, 50.0, 98.0, 100.0):
            a, b = np.percentile(x, q), np_percentile(x, q)
            assert a == b and type(a) is type(b), (n, q, x.dtype)
            c, d = np.percentile(x, [q, 98.0])[0], np_percentile(x, q, weak=False)
            assert c == d and type(c) is type(d), (n, q, x.dtype)
        m, mm = np.median(x), np_median(x)
        assert m == mm and type(m) is type(mm)


def _front_points_plain(z, a, b, cfg):
    """trunk_front._front_points as first written (stacked design matrix, boolean-indexed refits)."""
    none = np.zeros(len(z), bool)
    if len(z) < 60:
        return none
    a, b = a - a.mean(), b - b.mean()
    zc = float(np.partition(z, len(z) // 2)[len(z) // 2])
    thr = cfg.front_min_m + cfg.front_noise_sigmas * 1.5e-3 * zc * zc
    trim = min(thr, cfg.front_fit_trim_m + 1.5e-3 * zc * zc) if cfg.front_fit_trim_m > 0 else thr
    step = -(-len(z) // max(1, cfg.front_fit_max_samples))
    sa, sb, sz = a[::step], b[::step], z[::step]
    As = np.stack([np.ones_like(sa), sa, sb, sa * sa, sb * sb, sa * sb], axis=1)
    keep = np.ones(len(sz), bool)
    coef = None
    for _ in range(cfg.front_fit_iterations):
        if keep.sum() < 30:
            return none
        M = As[keep]
        coef = np.linalg.solve(M.T @ M, M.T @ sz[keep])
        new_keep = sz - As @ coef >= -trim
        if cfg.front_fit_trim_behind:
            new_keep &= sz - As @ coef <= thr
        if np.array_equal(new_keep, keep):
            break
        keep = new_keep
    resid = z - (coef[0] + coef[1] * a + coef[2] * b + coef[3] * a * a + coef[4] * b * b + coef[5] * a * b)
    return resid < -thr


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_front_surface_test_is_its_plain_formulation_to_the_bit(seed):
    from woz_console.perception.trunk_front import _front_points

    rng = np.random.default_rng(seed)
    cfg = CFG.trunks
    n = int(rng.integers(3000, 9000))
    lat = rng.uniform(-0.18, 0.18, n)
    hgt = rng.uniform(1.0, 1.45, n)
    z = 2.2 + 0.8 * lat ** 2 + 0.3 * (hgt - 1.2) ** 2 + rng.normal(0, 0.006, n)  # a curved chest
    arm = (np.abs(hgt - 1.2) < 0.05) & (lat > -0.1)  # a forearm across it, 8 cm in front
    z[arm] -= 0.08
    got, _ = _front_points(z, lat, hgt, cfg)
    assert np.array_equal(got, _front_points_plain(z, lat, hgt, cfg))
    assert got[arm].mean() > 0.95 and got[~arm].mean() < 0.01


def _chest_band_points(*, seed: int, depth_m: float, noise_m: float, n: int = 8000):
    """Points of a curved chest's upper-trunk band: (lateral m, height m, depth m), Kinect-like noise."""
    rng = np.random.default_rng(seed)
    lat = rng.uniform(-0.17, 0.17, n)
    hgt = rng.uniform(1.0, 1.45, n)
    z = depth_m + 0.8 * lat ** 2 + 0.3 * (hgt - 1.2) ** 2 + rng.normal(0, noise_m, n)
    return lat, hgt, z


def test_arms_covering_a_quarter_of_the_chest_do_not_pull_its_surface_forward():
    # Grasping an elbow / arms crossed: upper arms over ~30 % of the chest, 6 cm in front of
    # it. Trimmed only at the arm threshold, the first least-squares surface sits ~1.8 cm in
    # front of the chest and the arms stay "trunk"; trimmed at the chest's own scatter, they go.
    from dataclasses import replace
    from woz_console.perception.trunk_front import _front_points

    lat, hgt, z = _chest_band_points(seed=11, depth_m=2.0, noise_m=0.006)
    arm = (np.abs(lat) > 0.07) & (hgt < 1.3) & (hgt > 1.05)
    assert 0.25 < arm.mean() < 0.35
    z[arm] -= 0.06
    got, _ = _front_points(z, lat, hgt, CFG.trunks)
    assert got[arm].mean() > 0.95 and got[~arm].mean() < 0.01
    old, _ = _front_points(z, lat, hgt, replace(CFG.trunks, front_fit_trim_m=0.0))
    assert old[arm].mean() < 0.5  # the behaviour this replaces (the test can tell them apart)


def test_an_arm_drawn_in_over_the_chest_side_is_cut_whole_by_hysteresis():
    # An upper arm lying over the chest: 8 cm in front over most of it, only 2.5 cm where it
    # meets the chest's side (under the 3.5 cm + 2 sigma arm threshold). The arm threshold alone
    # cuts the arm in two there; grown from the arm's limb-wide front patch through points in
    # front by more than the trunk's own scatter, it comes whole. A lone 2.5 cm bulge and a
    # 2 px rim of near readings start no growth.
    from woz_console.perception.segmentation_config import TrunkConfig
    from woz_console.perception.trunk_front import _in_front_of_surface

    lat, hts, chest, depth = curved_chest(seed=7)
    arm = np.zeros(lat.shape, bool)
    arm[20:110, 10:25] = True  # 15 px: 0.048 H at seed_px = 5 (= 0.016 H)
    side = np.zeros(lat.shape, bool)
    side[60:80, 10:25] = True  # where the arm meets the chest's side
    depth[arm] = chest[arm] - 0.08
    depth[side] = chest[side] - 0.025
    bulge = np.zeros(lat.shape, bool)
    bulge[30:50, 70:100] = True
    depth[bulge] = chest[bulge] - 0.025
    rim = np.zeros(lat.shape, bool)
    rim[120:140, 60:62] = True  # a forearm's mixed-reading edge
    depth[rim] = chest[rim] - 0.08
    below_rim = np.zeros(lat.shape, bool)
    below_rim[118:142, 62:90] = True
    depth[below_rim] = chest[below_rim] - 0.025
    trunk = np.ones(lat.shape, bool)
    on = TrunkConfig(front_grow_m=0.015)  # (the measured value; off by default)
    args = (trunk, hts.astype(np.float32), lat.astype(np.float32), depth.astype(np.float32), on)
    plain = _in_front_of_surface(*args)
    assert plain[arm & ~side].mean() > 0.95 and plain[side].mean() < 0.05
    grown = _in_front_of_surface(*args, seed_px=5)
    assert grown[arm].mean() > 0.95
    assert grown[bulge].mean() < 0.05 and grown[below_rim].mean() < 0.05
    assert grown[~(arm | rim)].mean() < 0.01
    # off: the plain test
    off = _in_front_of_surface(*args[:4], TrunkConfig(), seed_px=5)
    assert np.array_equal(off, plain)


def test_an_upper_arm_piece_cut_off_by_a_forearm_joins_its_arm():
    # Components: 1 = an upper arm (right of the midline in the crop), 2 = its elbow end below
    # a forearm lying across it, 3 = a piece as far again below, 4 = a piece on the other
    # side, 5 = a piece next to the arm that no forearm touches.
    from kinect_io.body import PartLabel
    from woz_console.perception.trunks import _join_occluded_pieces

    comp = np.zeros((120, 120), np.int32)
    comp[10:50, 80:100] = 1
    comp[62:75, 80:100] = 2
    comp[100:110, 80:100] = 3
    comp[62:75, 10:30] = 4
    comp[10:30, 104:112] = 5
    forearm = np.zeros(comp.shape, bool)
    forearm[50:62, 20:115] = True  # across the arm (and touching 2, 3's far side no)
    forearm[95:100, 0:20] = True  # (touches nothing of 3)
    lut = np.zeros(6, np.uint8)
    lut[1] = PartLabel.LEFT_UPPER_ARM
    left = np.array([False, True, True, True, False, True])
    small = np.array([False, False, True, True, True, True])
    _join_occluded_pieces(lut, comp, small, left, forearm, gap_px=14)
    assert lut[2] == PartLabel.LEFT_UPPER_ARM
    assert lut[3] == 0 and lut[4] == 0 and lut[5] == 0
    # a piece farther than the gap is not joined
    lut2 = np.zeros(6, np.uint8)
    lut2[1] = PartLabel.LEFT_UPPER_ARM
    _join_occluded_pieces(lut2, comp, small, left, forearm, gap_px=5)
    assert lut2[2] == 0


def test_a_hand_behind_the_back_does_not_bend_the_chest_surface():
    # The hand behind the back showing beside the waist (the foreground keeps it: ForegroundConfig.
    # limb_piece_min_area_m2), 0.30 m behind the chest in the upper-trunk band. Left in the refits,
    # the least-squares surface bends back towards it and 40 % of the chest goes "in front";
    # left out as it is left out in front (TrunkConfig.front_fit_trim_behind), none does.
    from dataclasses import replace
    from woz_console.perception.trunk_front import _front_points

    lat, hgt, z = _chest_band_points(seed=3, depth_m=1.5, noise_m=0.004)
    hand = (lat > 0.12) & (hgt < 1.12)  # 4 % of the band's points
    z[hand] += 0.30
    got, _ = _front_points(z, lat, hgt, CFG.trunks)
    assert got.mean() == 0.0
    old, _ = _front_points(z, lat, hgt, replace(CFG.trunks, front_fit_trim_behind=False))
    assert old[~hand].mean() > 0.2  # the behaviour this replaces (the test can tell them apart)


def test_a_sliver_of_the_chest_flank_is_not_an_upper_arm():
    # What remains beside the trunks: a raised upper arm (18 px broad) and, joined to its lower
    # end, a 3 px column of the chest's flank just past the trunk's half-width. Opened at
    # TrunkConfig.arm_open_px (4), the column goes, the arm stays.
    from woz_console.perception.trunks import _open_thin

    rest = np.zeros((200, 120), bool)
    rest[20:90, 40:58] = True  # the upper arm
    rest[90:170, 55:58] = True  # the flank's sliver below it
    opened = _open_thin(rest, CFG.trunks.arm_open_px)
    assert opened[20:90, 40:58].all()
    assert not opened[95:170].any()
    assert not (opened & ~rest).any()
    assert np.array_equal(_open_thin(rest, 1), rest)  # under 2 px: nothing to open


def test_the_upper_arm_box_does_not_run_down_the_flank(init):
    # segment_trunks as a whole: a 2 px column of foreground along the chest's side just past the
    # trunk's half-width, joined to the arm at the shoulder, is not the arm's (its box's bottom
    # stays at the arm's) -- with the opening off it is (the test can tell them apart).
    from dataclasses import replace

    frame, truth = person_frame(dist_m=2.5, noise_m=0.002)
    fg = extract_foreground(frame, config=CFG)
    regions = classify_skin_regions(detect_skin(frame, fg, config=CFG), frame.depth_m, frame.intrinsics, config=CFG)
    sep = separate_regions(regions, midline_x_px=320.0, depth_m=fg.person_depth_m, intrinsics=frame.intrinsics,
                           config=CFG)
    labels, _ = segment_trunks(frame, fg.mask, sep, init, config=CFG)
    arm = labels == PartLabel.RIGHT_UPPER_ARM
    ys, xs = np.nonzero(arm)
    bottom = ys.max()
    # a 2 px column beside the arm's inner edge, from its lower end 40 rows down, at its depth
    col = xs.max()
    mask = fg.mask.copy()
    mask[bottom - 5:bottom + 40, col + 1:col + 3] = True
    depth = frame.depth_m.copy()
    depth[bottom - 5:bottom + 40, col + 1:col + 3] = np.median(frame.depth_m[arm])
    frame2 = replace(frame, depth_m=depth)
    lab_on, _ = segment_trunks(frame2, mask, sep, init, config=CFG)
    off = replace(CFG, trunks=replace(CFG.trunks, arm_open_px=0))
    lab_off, _ = segment_trunks(frame2, mask, sep, init, config=off)
    assert np.nonzero(lab_on == PartLabel.RIGHT_UPPER_ARM)[0].max() <= bottom + 3
    assert np.nonzero(lab_off == PartLabel.RIGHT_UPPER_ARM)[0].max() >= bottom + 20


@pytest.mark.parametrize("k", [3, 4, 5])
def test_open_thin_is_the_union_of_the_squares_inside_the_mask(k):
    # (an even k too: cv2's MORPH_OPEN would shift that result by a pixel)
    import cv2
    from woz_console.perception.trunks import _open_thin

    m = np.random.default_rng(k).random((50, 50)) > 0.3
    m = cv2.dilate(m.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    ref = np.zeros_like(m)
    for y in range(50 - k + 1):
        for x in range(50 - k + 1):
            if m[y:y + k, x:x + k].all():
                ref[y:y + k, x:x + k] = True
    assert np.array_equal(_open_thin(m, k), ref)
