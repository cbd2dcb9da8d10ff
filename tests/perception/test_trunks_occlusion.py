"""The upper trunk's occluding-edge test (trunk_occlusion): an arm's outline is a depth step towards the camera."""

import numpy as np

from woz_console.perception.segmentation_config import ForegroundConfig, TrunkConfig
from woz_console.perception.trunk_occlusion import behind_occluding_edge, step_threshold_m

FX = 580.0


def _turned_chest(depth_m=1.8, yaw_deg=25.0, noise_m=0.0, seed=0, quantise=True):
    """A chest 0.32 m broad and 0.40 m tall, turned by yaw (its +lateral side nearer), with
    an elliptic cross-section (convex: it recedes towards both sides), on a (rows, cols) crop.
    Returns (lateral (h, w), depth (h, w), chest mask)."""
    rng = np.random.default_rng(seed)
    px = depth_m / FX
    w, h = int(0.40 / px), int(0.40 / px)
    lat = (np.arange(w) - w / 2)[None, :] * px * np.ones((h, 1))
    half = 0.16
    u = np.clip(lat / half, -1, 1)
    bulge = 0.10 * np.sqrt(1 - u * u)  # half depth of the section
    z = depth_m - bulge - np.tan(np.radians(yaw_deg)) * lat
    chest = np.abs(lat) <= half * 0.98
    if noise_m:
        z = z + rng.normal(0, noise_m, z.shape)
    if quantise:  # the Kinect v1's disparity steps at this depth
        q = 2.87e-3 * depth_m * depth_m
        z = np.round(z / q) * q
    return lat, z.astype(np.float32), chest


def _run(lat, z, mask, depth_m, cfg=TrunkConfig(occluding_step_min_m=0.01)):
    idx = np.flatnonzero(mask)
    thr = step_threshold_m(depth_m, cfg.occluding_step_min_m, cfg.occluding_step_levels, ForegroundConfig())
    open_px = int(round(cfg.front_seed_ratio * 1.75 * FX / depth_m))
    flags = behind_occluding_edge(idx, mask.shape[1], z.ravel(), lat.ravel().take(idx) > 0, thr,
                                  cfg.occluding_step_gap_px, open_px)
    out = np.zeros(mask.size, bool)
    out[idx[flags]] = True
    return out.reshape(mask.shape)


def test_a_smooth_turned_chest_has_no_occluding_edge():
    for yaw in (0.0, 25.0, -35.0):
        lat, z, chest = _turned_chest(yaw_deg=yaw, noise_m=0.003, seed=1)
        assert _run(lat, z, chest, 1.8).sum() == 0, yaw


def test_an_arm_over_the_turned_chest_side_is_cut_at_its_outline():
    # An upper arm (0.09 m broad) lying over the chest's nearer side, 3 cm nearer than the
    # chest at its inner outline (the chest turned 25 deg: the arm is at the depth the chest's
    # own slope would reach there, so no threshold off a fitted surface separates it).
    lat, z, chest = _turned_chest(yaw_deg=25.0, noise_m=0.003, seed=2)
    arm = (lat > 0.05) & (lat < 0.14)
    z = z.copy()
    z[arm] = (z[arm] - 0.03)
    got = _run(lat, z, chest, 1.8)
    assert got[arm].mean() > 0.9
    assert got[chest & ~arm & (lat < 0.05)].mean() < 0.01
    # the chest beyond the arm (past its outer outline, a step back) stays chest
    assert got[chest & (lat > 0.15)].mean() < 0.1


def test_the_step_is_mirrored_on_the_other_side_and_a_speck_marks_nothing():
    lat, z, chest = _turned_chest(yaw_deg=-20.0, noise_m=0.003, seed=3)
    arm = (lat < -0.06) & (lat > -0.15)
    z = z.copy()
    z[arm] -= 0.04
    speck = np.zeros_like(chest)
    speck[40:43, 30:33] = True  # a 3 px noise speck far nearer, on the other side
    speck &= lat > 0
    z[speck] -= 0.2
    got = _run(lat, z, chest, 1.8)
    assert got[arm].mean() > 0.9
    assert got[chest & ~arm].mean() < 0.01


def test_a_step_under_the_threshold_is_kept_as_chest():
    # 1.5 cm at 3 m is within one disparity step (2.6 cm) plus the 1 cm margin: kept
    lat, z, chest = _turned_chest(depth_m=3.0, yaw_deg=10.0, noise_m=0.0, seed=4, quantise=False)
    arm = (lat > 0.05) & (lat < 0.14)
    z = z.copy()
    z[arm] -= 0.015
    assert _run(lat, z, chest, 3.0).sum() == 0
    z[arm] -= 0.03  # 4.5 cm: past it
    assert _run(lat, z, chest, 3.0)[arm].mean() > 0.9



def _plain(idx, width, depth_f, side, threshold_m, gap_px, open_px):
    """behind_occluding_edge as a row scan: going outward along each row on each side, a step
    nearer starts the arm, a step back ends it (the plain formulation of the sparse runs)."""
    import cv2

    h = depth_f.size // width
    z = depth_f.reshape(h, width)
    s = np.zeros((h, width), int)
    r, c = np.divmod(idx, width)
    s[r, c] = np.where(side, 1, -1)
    arm = np.zeros((h, width), bool)
    for y in np.unique(r):
        for sgn in (1, -1):
            state = False
            for x in (range(width) if sgn > 0 else range(width - 1, -1, -1)):
                xi = x - sgn * gap_px
                if 0 <= xi < width and s[y, x] == sgn and s[y, xi] == sgn:
                    dz = z[y, x] - z[y, xi]
                    if dz < -threshold_m:
                        state = True
                    elif dz > threshold_m:
                        state = False
                if state and s[y, x] == sgn:
                    arm[y, x] = True
    k = int(open_px) | 1
    arm8 = cv2.morphologyEx(arm.astype(np.uint8), cv2.MORPH_OPEN, np.ones((k, k), np.uint8),
                            borderType=cv2.BORDER_CONSTANT, borderValue=0)
    return arm8[r, c] > 0


def test_the_sparse_runs_are_the_row_scan():
    rng = np.random.default_rng(7)
    flagged = 0
    for trial in range(4):
        lat, z, chest = _turned_chest(yaw_deg=rng.uniform(-30, 30), noise_m=0.004, seed=trial)
        z = z.copy()
        h, w = z.shape
        for _ in range(3):  # bars nearer and farther, some crossing the midline
            y0, x0 = rng.integers(0, h - 20), rng.integers(0, w - 10)
            z[y0:y0 + rng.integers(10, 60), x0:x0 + rng.integers(5, 30)] += rng.choice([-0.05, -0.03, 0.04])
        cand = chest & (rng.random(chest.shape) > 0.03)  # holes (no reading / not trunk)
        cand[:5] = False
        idx = np.flatnonzero(cand)
        side = lat.ravel().take(idx) > rng.uniform(-0.02, 0.02)
        for g, k in ((2, 5), (1, 1), (3, 8)):
            got = behind_occluding_edge(idx, w, z.ravel(), side, 0.025, g, k)
            want = _plain(idx, w, z.ravel(), side, 0.025, g, k)
            assert np.array_equal(got, want), (trial, g, k, int((got != want).sum()))
            flagged += int(got.sum())
    assert flagged > 500  # (the bars are found: the comparison is not of two empty answers)


def test_segment_trunks_with_the_edge_test_on_gives_the_crossed_arms_back():
    # A seeded synthetic person (as test_trunks' synthetic_person): arms crossed in front at
    # 1.6 m. With TrunkConfig.occluding_step_min_m on, fewer GT upper-arm pixels are labelled
    # upper trunk; the start pose (arms at the sides) keeps its upper trunk.
    from seeded_crossed_person import trunk_option_effect

    (n_off, _), (n_on, _), start_off, start_on = trunk_option_effect(occluding_step_min_m=0.01)
    assert n_on < n_off
    assert start_on > start_off - 0.01
