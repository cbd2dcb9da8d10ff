"""Kinect v1 disparity model and depth-to-colour registration."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinect_io.errors import InputError
from kinect_io.frames import CameraIntrinsics
from kinect_io.registration import (
    KINECT_V1_CALIBRATION,
    KINECT_V1_DISPARITY,
    DepthCalibration,
    meters_to_raw,
    raw_to_meters,
    register_depth_to_color,
    reproject_depth,
    unregister_depth_from_color,
)

SMALL = CameraIntrinsics(fx=100.0, fy=100.0, cx=39.5, cy=29.5, width=80, height=60)


def test_raw_to_meters_matches_published_formula():
    raw = np.array([0, 300, 600, 800, 1000, 1050], dtype=np.uint16)
    expected = 1.0 / (raw * -0.0030711016 + 3.3309495161)
    got = raw_to_meters(raw)
    assert got.dtype == np.float32
    np.testing.assert_allclose(got, expected, rtol=1e-6)


def test_raw_no_reading_and_out_of_model_codes_give_zero():
    raw = np.array([2047, 1084, 1090, 2000, 4000, 65535], dtype=np.uint16)
    assert np.all(raw_to_meters(raw) == 0)


def test_depth_increases_with_raw_inside_range():
    z = raw_to_meters(np.arange(0, 1050, dtype=np.uint16))
    assert np.all(np.diff(z) > 0)


def test_meters_to_raw_round_trip_within_half_a_disparity_step():
    z = np.linspace(0.5, 8.0, 2000).astype(np.float32)
    back = raw_to_meters(meters_to_raw(z))
    err = np.abs(back - z)
    # second-order term of the step is tiny; allow 1 % slack on the half step
    assert np.all(err <= 0.505 * KINECT_V1_DISPARITY.step_m(np.maximum(z, back)) + 1e-6)
    # and the quantisation is real (not a lossless pass-through)
    assert err.max() > 0.01


def test_meters_to_raw_invalid_inputs_are_no_reading():
    z = np.array([0.0, -1.0, np.nan, np.inf, 25.0, 0.1])
    assert np.all(meters_to_raw(z) == 2047)
    assert meters_to_raw(np.zeros((3, 4))).dtype == np.uint16


def test_disparity_step_grows_with_z_squared():
    s1, s2 = KINECT_V1_DISPARITY.step_m(1.0), KINECT_V1_DISPARITY.step_m(2.0)
    assert s2 == pytest.approx(4 * s1)
    assert 0.002 < s1 < 0.004  # ~3 mm at 1 m, the known Kinect v1 figure


def _calib(t=(0.0, 0.0, 0.0), R=np.eye(3)):
    return DepthCalibration(depth=SMALL, color=SMALL, R_color_depth=R, t_color_depth_m=t)


def test_identity_calibration_is_identity():
    rng = np.random.default_rng(1)
    depth = rng.uniform(0.8, 3.0, (60, 80)).astype(np.float32)
    depth[rng.random((60, 80)) < 0.1] = 0
    out = register_depth_to_color(depth, _calib())
    np.testing.assert_allclose(out, depth, atol=1e-6)


def test_translation_shifts_by_disparity():
    depth = np.zeros((60, 80), np.float32)
    depth[20:40, 20:30] = 2.0
    out = register_depth_to_color(depth, _calib(t=(0.2, 0.0, 0.0)))
    # p_color.x = p_depth.x + 0.2 m -> u shifts by fx * 0.2 / z = 10 px
    assert np.allclose(out[20:40, 30:40], 2.0)
    assert np.all(out[20:40, 20:30] == 0)


def test_zbuffer_nearest_wins():
    depth = np.zeros((60, 80), np.float32)
    depth[10:50, 40:45] = 4.0  # far strip
    depth[10:50, 25:30] = 1.0  # near strip
    # u shifts by fx*t/z: 100 t px at 1 m, 25 t px at 4 m; t = 0.2 m moves the near strip
    # 20 px and the far one 5 px, so both land on columns 45..49.
    t = 0.2
    out = register_depth_to_color(depth, _calib(t=(t, 0.0, 0.0)))
    assert np.allclose(out[10:50, 45:50], 1.0)
    assert not np.any(np.isclose(out, 4.0))  # the far strip is entirely hidden


def test_unregister_then_register_recovers_depth():
    color = CameraIntrinsics()
    depth = np.full((480, 640), 2.5, np.float32)
    depth[150:350, 250:400] = 1.4
    raw_view = unregister_depth_from_color(depth, KINECT_V1_CALIBRATION, color)
    back = register_depth_to_color(raw_view, KINECT_V1_CALIBRATION, color)
    both = (back > 0) & (depth > 0)
    assert both.mean() > 0.75  # the depth camera sees less than the colour camera's view
    # except a pixel or two along the box's edge, the values come back
    err = np.abs(back - depth)[both]
    assert np.percentile(err, 99) < 1e-3


def test_registered_default_moves_depth_like_a_kinect():
    # Kinect v1: depth camera is ~2.5 cm to one side of colour; a plane at 2 m moves by
    # about fx*t/z ~ 5 px plus the principal-point difference; content must move.
    depth = np.zeros((480, 640), np.float32)
    depth[200:280, 300:340] = 2.0
    out = register_depth_to_color(depth, KINECT_V1_CALIBRATION)
    assert out.shape == (480, 640) and out.dtype == np.float32
    ys, xs = np.nonzero(out)
    assert 0 < abs(xs.mean() - 319.5) < 40 and abs(ys.mean() - 239.5) < 40
    assert out[out > 0].mean() == pytest.approx(2.0 - 0.011, abs=0.02)  # t_z ~ -1.1 cm


def test_reproject_rejects_wrong_shape():
    with pytest.raises(ValueError, match="depth_m must be"):
        reproject_depth(np.zeros((10, 10)), SMALL, SMALL, np.eye(3), np.zeros(3))


def test_calibration_file_round_trip_json_and_toml(tmp_path):
    path = tmp_path / "calib.json"
    KINECT_V1_CALIBRATION.save(path)
    assert DepthCalibration.from_file(path) == KINECT_V1_CALIBRATION
    toml = tmp_path / "calib.toml"
    toml.write_text('t_color_depth_m = [0.025, 0.0, 0.0]\n'
                    '[depth_intrinsics]\nfx = 580.0\nfy = 580.0\ncx = 320\ncy = 240\n')
    cal = DepthCalibration.from_file(toml)
    assert cal.depth.fx == 580.0 and cal.t_color_depth_m == (0.025, 0.0, 0.0)
    assert cal.color == KINECT_V1_CALIBRATION.color  # missing keys keep defaults


@pytest.mark.parametrize("content, message", [
    ("{not json", "not valid JSON"),
    ('{"depth_intrinsic": {}}', "unknown field"),
    ('{"R_color_depth": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}', "not a rotation"),
    ('{"R_color_depth": [1, 2]}', "3x3"),
    ('{"t_color_depth_m": [25, 0, 0]}', "metres"),
    ('{"depth_intrinsics": {"fx": -1}}', "fx must be > 0"),
    ('{"disparity": {"a": 0.1}}', "a < 0"),
    ("[1, 2]", "expected a table"),
])
def test_bad_calibration_file_names_file_and_problem(tmp_path, content, message):
    path = tmp_path / "calib.json"
    path.write_text(content)
    with pytest.raises(InputError, match=message) as info:
        DepthCalibration.from_file(path)
    assert str(path) in str(info.value)


def test_missing_calibration_file(tmp_path):
    with pytest.raises(InputError, match="cannot read calibration file"):
        DepthCalibration.from_file(tmp_path / "nope.json")


def test_calibration_json_is_plain(tmp_path):
    data = json.loads(json.dumps(KINECT_V1_CALIBRATION.to_dict()))
    assert DepthCalibration.from_dict(data) == KINECT_V1_CALIBRATION
