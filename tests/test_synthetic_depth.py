"""Kinect v1 depth realism of the synthetic scene: range, quantisation, noise, shadow, holes."""

from __future__ import annotations

import numpy as np
import pytest

from kinect_io.body import PartLabel
from kinect_io.synthetic import DEFAULT_KINECT, open_synthetic
from kinect_io.synthetic.kinect_depth import noise_sigma_m, projector_shadow, quantise, sensor_depth


@pytest.fixture(scope="module")
def source():
    return open_synthetic("hold_crossed_front?seed=5&distance_m=1.5", realtime=False)


@pytest.fixture(scope="module")
def frame(source):
    return source.read_frame(10)


def test_no_readings_outside_half_to_four_metres(frame):
    d = frame.depth_m[frame.depth_m > 0]
    assert d.min() >= 0.5 and d.max() <= 4.0
    # far walls beyond 4 m give no reading; a plane crossing 0.5 m is cut too
    z = np.linspace(0.3, 5.0, 1000, dtype=np.float32)
    q = quantise(z)
    assert np.all(q[z < 0.49] == 0) and np.all(q[z > 4.05] == 0)


def test_quantisation_steps_grow_with_z_squared(frame):
    z = np.linspace(0.6, 3.9, 20000, dtype=np.float32)
    q = quantise(z)
    levels = np.unique(q[q > 0])
    steps = np.diff(levels)
    mids = levels[:-1]
    s1 = np.median(steps[np.abs(mids - 1.0) < 0.05])
    s3 = np.median(steps[np.abs(mids - 3.0) < 0.1])
    assert 0.002 < s1 < 0.0045  # ~3 mm at 1 m
    assert s3 / s1 == pytest.approx(9.0, rel=0.15)
    # the frame's own values are on those levels
    vals = np.unique(frame.depth_m[frame.depth_m > 0])
    assert np.allclose(quantise(vals), vals, atol=1e-6)


def test_axial_noise_grows_with_z():
    rng = np.random.default_rng(0)
    errs = {}
    for z in (1.0, 3.0):
        true = np.full((120, 160), z, np.float32)
        d = sensor_depth(true, rng, shadow=False)
        ok = d > 0
        errs[z] = np.std(d[ok] - z)
    assert errs[3.0] > 4 * errs[1.0]
    assert errs[3.0] == pytest.approx(noise_sigma_m(3.0), rel=0.5)


def test_projector_shadow_on_the_left_of_near_objects():
    z = np.full((50, 200), 3.0, np.float32)
    z[:, 100:140] = 1.0  # a near bar
    sh = projector_shadow(z)
    f, b = DEFAULT_KINECT.projector_focal_px, DEFAULT_KINECT.projector_baseline_m
    width = f * b * (1 / 1.0 - 1 / 3.0)
    cols = np.nonzero(sh[25])[0]
    assert cols.min() >= 100 - width - 2 and cols.max() < 100  # left of the bar only
    assert len(cols) == pytest.approx(width, abs=2)


def test_frame_has_shadow_edges_and_holes(source, frame):
    lab = frame.ground_truth.labels
    person = lab > 0
    bg = source.renderer.bg_z
    # count only where the room behind is in range (beyond 4 m there is no reading anyway)
    missing = (frame.depth_m == 0) & (bg > 0.6) & (bg < 3.8)
    rows = np.nonzero(person[:, :].any(axis=1))[0]
    left = right = 0
    for r in rows[:: 4]:
        cols = np.nonzero(person[r])[0]
        if cols.size == 0:
            continue
        left += missing[r, max(cols.min() - 12, 0):cols.min()].sum()
        right += missing[r, cols.max() + 1:cols.max() + 13].sum()
    assert left > 2 * right  # the projector shadow band is on the image's left
    # some labelled (person) pixels have no reading (edges, holes), most do
    frac = (frame.depth_m == 0)[person].mean()
    assert 0.01 < frac < 0.25
    # and the registered depth has no readings in the strip at the left image edge
    assert not frame.depth_m[:, :DEFAULT_KINECT.left_border_px].any()


def test_colour_has_noise_and_soft_edges(frame):
    rgb = frame.rgb.astype(float)
    lab = frame.ground_truth.labels
    trunk = lab == PartLabel.UPPER_TRUNK
    # not a flat fill: shading + noise give a spread of values on one garment
    assert rgb[trunk].std(axis=0).min() > 2.0
    # two frames of a held pose differ by sensor noise, not by structure
    src = open_synthetic("hold_crossed_front?seed=5&distance_m=1.5", realtime=False)
    a, b = src.read_frame(10).rgb.astype(float), src.read_frame(11).rgb.astype(float)
    diff = np.abs(a - b)
    assert 1.0 < diff.mean() < 8.0
