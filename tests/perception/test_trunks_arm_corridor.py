"""Step 6: an upper arm drawn in over the chest is cut from the upper trunk along its shoulder-to-elbow corridor."""

from dataclasses import replace

import numpy as np

from chest_grid import curved_chest
from woz_console.perception.segmentation_config import TrunkConfig
from woz_console.perception.trunk_front import _arm_corridors, _arm_ends, _in_corridors, _not_in_front

STATURE_M = 1.70
ON = TrunkConfig(arm_corridor_half_width_ratio=0.07)  # (the measured value; off by default)


def _band(a, b, p, q, r):
    return _in_corridors(a.ravel(), b.ravel(), [(p, q, r)]).reshape(a.shape)


def _scene():
    # An upper arm from the person's left shoulder (lateral +0.22 m at 0.45 m) in to an elbow in
    # front of the chest's side (+0.10 m, 0.10 m high): 8 cm in front of the chest where it lies
    # on it, only 3 cm over its upper part, where it meets the chest's side (under the 3.5 cm
    # + 2 sigma arm threshold). A 2.5 cm bulge of the chest on the other side, outside it.
    lat, hts, chest, depth = curved_chest()
    shoulder, elbow = (0.22, 0.45), (0.10, 0.10)
    arm = _band(lat, hts, shoulder, elbow, 0.045)
    upper = arm & (hts > 0.28)
    depth[arm & ~upper] = chest[arm & ~upper] - 0.08
    depth[upper] = chest[upper] - 0.03
    bulge = (lat < -0.02) & (lat > -0.10) & (hts > 0.25) & (hts < 0.35)
    depth[bulge] = chest[bulge] - 0.025
    return lat, hts, depth, arm, upper, bulge, shoulder, elbow


def _cut(lat, hts, depth, cfg, corridors):
    idx = np.arange(lat.size)
    kept = _not_in_front(idx, hts.ravel().astype(np.float32), lat.ravel().astype(np.float32),
                         depth.ravel().astype(np.float32), cfg, lat.shape, 5,
                         (lambda: corridors) if corridors is not None else None)
    out = np.ones(lat.size, bool)
    out[kept] = False
    return out.reshape(lat.shape)  # True = not upper trunk


def test_the_arm_over_the_chest_side_goes_whole_and_the_chest_stays():
    lat, hts, depth, arm, upper, bulge, shoulder, elbow = _scene()
    cfg = ON
    corridor = [(shoulder, elbow, cfg.arm_corridor_half_width_ratio * STATURE_M)]
    cut = _cut(lat, hts, depth, cfg, corridor)
    assert cut[arm].mean() > 0.95
    assert cut[bulge].mean() < 0.05
    assert cut[~arm].mean() < 0.01
    # without a corridor (off, or no lower arm to end it), the arm threshold alone: the 3 cm
    # part stays trunk (the behaviour this replaces -- the test tells them apart)
    plain = _cut(lat, hts, depth, replace(cfg, arm_corridor_half_width_ratio=0.0), None)
    assert plain[arm & ~upper].mean() > 0.95 and plain[upper].mean() < 0.05


def test_a_corridor_without_an_arm_in_front_takes_nothing():
    # Arms at the sides: the corridor runs down the chest's side, where its own points lie up to
    # 2.5 cm forward of the quadratic -- but no limb-wide patch past the arm threshold starts one.
    lat, hts, chest, depth = curved_chest()
    side = (lat > 0.09) & (hts < 0.40)
    depth[side] = chest[side] - 0.025
    corridor = [((0.22, 0.45), (0.12, 0.05), ON.arm_corridor_half_width_ratio * STATURE_M)]
    cut = _cut(lat, hts, depth, ON, corridor)
    assert cut.mean() < 0.005


def test_corridors_end_at_lower_arm_ends_on_their_side_within_an_upper_arm():
    # A forearm lying across the body (elbow in front of the left chest side, hand at the right
    # elbow): each of its ends within a stretched upper arm's length of the shoulder on its own
    # side of the midline ends a corridor there; an end farther than that is no elbow.
    cfg = ON
    shape = (200, 200)
    lat = np.linspace(-0.40, 0.40, shape[1])[None, :] * np.ones((shape[0], 1))
    hts = np.linspace(0.50, -0.30, shape[0])[:, None] * np.ones((1, shape[1]))
    fore = _band(lat, hts, (0.15, 0.10), (-0.15, 0.05), 0.03)
    ends = _arm_ends(fore, hts, lat)
    lo, hi = sorted(ends)
    assert abs(lo[0] + 0.15) < 0.03 and abs(hi[0] - 0.15) < 0.03  # (its axis ends, within its radius)
    got = _arm_corridors(fore, np.zeros(shape, bool), hts, lat, 0.0, 0.40, STATURE_M, cfg)
    sides = sorted(np.sign(s[0]) for s, e, r in got)
    assert sides == [-1.0, 1.0]
    for s, e, r in got:
        assert np.sign(e[0]) == np.sign(s[0]) and abs(s[0]) == np.float64(0.5 * 0.259 * STATURE_M)
        assert r == cfg.arm_corridor_half_width_ratio * STATURE_M
    # a forearm hanging far below the shoulders: neither end is an elbow within reach
    low = _band(lat, hts, (0.25, -0.10), (0.25, -0.28), 0.03)
    assert _arm_corridors(low, np.zeros(shape, bool), hts, lat, 0.0, 0.40, STATURE_M, cfg) == []
    # off
    off = replace(cfg, arm_corridor_half_width_ratio=0.0)
    assert _arm_corridors(fore, np.zeros(shape, bool), hts, lat, 0.0, 0.40, STATURE_M, off) == []
