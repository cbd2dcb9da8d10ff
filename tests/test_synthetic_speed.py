"""The renderer's speed caches change nothing: a held pose's re-used layer and a prepared sensor give the same arrays as from scratch."""

from __future__ import annotations

import numpy as np

from kinect_io.synthetic import open_synthetic
from kinect_io.synthetic.kinect_depth import prepare_sensor, sensor_depth


def test_prepared_sensor_is_bit_identical_to_sensor_depth():
    rng = np.random.default_rng(5)
    z = rng.uniform(0.3, 4.6, (120, 160)).astype(np.float32)
    z[40:80, 60:100] = 1.2  # a near block: projector shadow and edges
    z[rng.random(z.shape) < 0.05] = np.inf
    dark = rng.random(z.shape) < 0.2
    plain = sensor_depth(z, np.random.default_rng([9, 1]), dark=dark)
    prepared = sensor_depth(z, np.random.default_rng([9, 1]), dark=dark, prep=prepare_sensor(z))
    assert plain.dtype == prepared.dtype == np.float32
    assert np.array_equal(plain.view(np.uint32), prepared.view(np.uint32))
    assert (plain == 0).any() and (plain > 0).any()


def test_a_cached_body_layer_renders_the_same_frame_as_a_fresh_renderer():
    # Frames 40-44 of the study default are inside the initialisation hold (one cached layer);
    # 230 is in a transition. A fresh renderer for each frame has no cache to re-use.
    warm = open_synthetic("study", realtime=False)
    for i in (40, 41, 42, 43, 44, 230):
        a = warm.read_frame(i)
        b = open_synthetic("study", realtime=False).read_frame(i)
        assert np.array_equal(a.rgb, b.rgb), i
        assert np.array_equal(a.depth_m.view(np.uint32), b.depth_m.view(np.uint32)), i
        assert np.array_equal(a.ground_truth.labels, b.ground_truth.labels), i
    assert warm.renderer._cache, "the held frames should have re-used a cached layer"


def test_the_prepared_sensor_matches_the_plain_per_frame_rule():
    # sensor_depth_prepared's noisy surface is zt + noise * sigma on the surface and +0 off it
    # (formed without a masking pass: a sigma of 0 off the surface); the rest written out plainly.
    import cv2

    from kinect_io.synthetic.kinect_depth import DEFAULT_KINECT as cfg
    from kinect_io.synthetic.kinect_depth import quantise, sensor_depth_prepared

    rng = np.random.default_rng(11)
    z_true = rng.uniform(0.3, 4.6, (90, 120)).astype(np.float32)
    z_true[30:60, 40:80] = 1.1
    z_true[rng.random(z_true.shape) < 0.1] = np.inf
    prep = prepare_sensor(z_true)
    noise = rng.standard_normal(z_true.shape).astype(np.float32)
    noise[~prep.valid] = -np.abs(noise[~prep.valid])  # negative noise off the surface: -0 * ... must give +0
    u1, u2 = rng.random((2,) + z_true.shape, np.float32)
    dark = rng.random(z_true.shape) < 0.3
    z = noise * prep.sigma_m + prep.zt
    z[~prep.valid] = 0.0
    want = quantise(z, cfg)
    want[(want == 0) & prep.in_range] = prep.zq_clean[(want == 0) & prep.in_range]
    holes = cv2.dilate(((u2 < cfg.hole_rate) | (dark & (u2 > 1.0 - cfg.dark_material_drop_p))).view(np.uint8),
                       cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))).view(bool)
    want[((u1 < cfg.edge_drop_p) & prep.edges) | prep.lost_static | holes] = 0.0
    got = sensor_depth_prepared(prep, noise, (u1, u2), dark=dark, cfg=cfg)
    assert np.array_equal(got.view(np.uint32), want.view(np.uint32))  # bit for bit, +0 included
    assert (got == 0).any() and (got > 0).any()
