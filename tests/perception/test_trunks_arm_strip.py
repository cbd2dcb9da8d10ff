"""The upper arm's inner strip inside the chest band (trunk_occlusion.arm_strip): an arm adjoining the band from outside is an upper arm's breadth across."""

import numpy as np

from woz_console.perception.trunk_config import TrunkConfig
from woz_console.perception.trunk_occlusion import arm_strip

FX = 580.0
STATURE_M = 1.75


ARM_M = 2 * 0.027 * STATURE_M  # the upper arm's diameter (ANSUR biceps girth / pi): TrunkConfig's breadth


def _scene(depth_m=2.0, chest_half_m=0.10, band_half_m=0.14, arm_m=ARM_M, arm_dz_m=0.0, arm_inner_m=None,
           both_sides=True, seed=0):
    """A chest (a flat patch chest_half_m either side of the midline, at depth_m) with an upper arm
    arm_m broad beside it on the +x side (and mirrored on -x when both_sides), whose inner edge is
    at arm_inner_m from the midline (default: the chest's edge: the arm covers nothing) and which
    lies arm_dz_m behind the chest. The chest band is the pixels within band_half_m of the
    midline. Returns (upper flat idx, outside flat idx, width, depth_f, lateral (h, w), arm mask)."""
    rng = np.random.default_rng(seed)
    px = depth_m / FX
    h, w = 60, int(0.60 / px)
    lat = (np.arange(w) - w / 2 + 0.5)[None, :] * px * np.ones((h, 1))
    inner = chest_half_m if arm_inner_m is None else arm_inner_m
    chest = np.abs(lat) <= chest_half_m
    arm = (lat > inner) & (lat <= inner + arm_m)
    if both_sides:
        arm |= (lat < -inner) & (lat >= -inner - arm_m)
    z = np.full((h, w), depth_m, np.float64) + rng.normal(0.0, 0.003, (h, w))
    z[arm] += arm_dz_m
    body = chest | arm
    z[~body] = 0.0
    band = body & (np.abs(lat) <= band_half_m)
    return (np.flatnonzero(band), np.flatnonzero(body & ~band), w, z.astype(np.float32).ravel(), lat, arm)


def _run(upper, outside, w, z, depth_m=2.0, cfg=TrunkConfig(arm_strip_breadth_ratio=0.054)):
    b_px = 2 * 0.027 * STATURE_M * FX / depth_m  # the upper arm's diameter (TrunkConfig)
    min_out = max(cfg.arm_strip_min_out_px, int(np.ceil(cfg.arm_strip_min_out_share * b_px)))
    flags = arm_strip(upper, outside, w, z, b_px, min_out, cfg.arm_strip_behind_m,
                      min_take_px=int(np.ceil(cfg.arm_strip_min_take_share * b_px)))
    out = np.zeros(z.size, bool)
    out[upper[flags]] = True
    return out


def test_an_arm_drawn_over_the_chest_flank_gives_its_inner_strip_back():
    # the arms' inner edges 4 cm inside the band's edge (grasping an elbow): the band holds
    # ~12 px of each arm, which are the arm's
    upper, outside, w, z, lat, arm = _scene(arm_inner_m=0.10)
    got = _run(upper, outside, w, z).reshape(lat.shape)
    in_band = np.zeros(z.size, bool)
    in_band[upper] = True
    in_band = in_band.reshape(lat.shape)
    assert got[arm & in_band].mean() > 0.9
    chest = in_band & ~arm
    assert got[chest].mean() < 0.05  # (at most a column of chest per side)
    assert got[chest & (np.abs(lat) < 0.08)].sum() == 0


def test_an_arm_hanging_beside_the_chest_takes_no_chest():
    # the arms wholly outside the band (their outside run is a full breadth): nothing changes
    upper, outside, w, z, lat, arm = _scene(chest_half_m=0.14, arm_inner_m=0.14)
    assert _run(upper, outside, w, z).sum() == 0
    # nor for an arm 10 % thinner than the anthropometric breadth (its run 3 px short at 2 m:
    # under TrunkConfig.arm_strip_min_take_share of it), which would otherwise take 3 px of
    # chest a row
    upper, outside, w, z, lat, arm = _scene(chest_half_m=0.14, arm_inner_m=0.14, arm_m=0.9 * ARM_M)
    assert _run(upper, outside, w, z).sum() == 0
    no_share = TrunkConfig(arm_strip_breadth_ratio=0.054, arm_strip_min_take_share=0.0)
    assert _run(upper, outside, w, z, cfg=no_share).sum() > 0


def test_an_arm_behind_the_chest_or_a_flank_spill_is_no_strip():
    # an arm going behind the back shows a sliver beside the chest, 10 cm behind it: the chest
    # beside it stays chest
    upper, outside, w, z, lat, arm = _scene(chest_half_m=0.14, arm_inner_m=0.14, arm_m=0.02, arm_dz_m=0.10)
    assert _run(upper, outside, w, z).sum() == 0
    # the chest itself 2 px past the band's edge (its midline or half-width a little off)
    upper, outside, w, z, lat, arm = _scene(chest_half_m=0.147, band_half_m=0.14, arm_m=0.0)
    assert len(outside) > 0
    assert _run(upper, outside, w, z).sum() == 0


def test_segment_trunks_with_the_strip_gives_the_crossed_arms_back_and_keeps_the_start_pose():
    # A seeded synthetic person (test_trunks' synthetic_person): arms crossed in front at 1.6 m.
    # With TrunkConfig.arm_strip_breadth_ratio on, fewer GT upper-arm pixels are labelled upper
    # trunk; the start pose (arms hanging beside the chest) keeps its upper trunk.
    from seeded_crossed_person import trunk_option_effect

    (n_off, iou_off), (n_on, iou_on), start_off, start_on = trunk_option_effect(arm_strip_breadth_ratio=0.054)
    assert n_on < n_off and iou_on > iou_off, (n_on, n_off, iou_on, iou_off)  # (992 -> 107, .794 -> .863)
    assert start_on > start_off - 0.01
