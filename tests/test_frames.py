"""The frame model: CameraIntrinsics (defaults, files, projection) and RGBDFrame invariants."""

from __future__ import annotations

import numpy as np
import pytest

from kinect_io.errors import InputError
from kinect_io.frames import KINECT_V1_INTRINSICS, CameraIntrinsics, RGBDFrame


def test_kinect_v1_defaults():
    k = KINECT_V1_INTRINSICS
    assert (k.fx, k.fy, k.cx, k.cy, k.width, k.height) == (525.0, 525.0, 319.5, 239.5, 640, 480)
    np.testing.assert_array_equal(k.K, [[525, 0, 319.5], [0, 525, 239.5], [0, 0, 1]])


def test_backproject_project_round_trip():
    k = KINECT_V1_INTRINSICS
    rng = np.random.default_rng(0)
    u, v, z = rng.uniform(0, 640, 50), rng.uniform(0, 480, 50), rng.uniform(0.5, 5, 50)
    pts = k.backproject(u, v, z)
    assert pts.shape == (50, 3)
    np.testing.assert_allclose(pts[:, 2], z)
    np.testing.assert_allclose(k.project(pts), np.stack([u, v], axis=-1), atol=1e-9)
    # x right, y down: a pixel right of and below the centre is at +x, +y
    x, y, _ = k.backproject(np.array([400.0]), np.array([300.0]), np.array([2.0]))[0]
    assert x > 0 and y > 0


@pytest.mark.parametrize("kwargs, message", [
    ({"fx": 0}, "fx must be > 0"),
    ({"fy": -3}, "fy must be > 0"),
    ({"width": 0}, "width must be a positive integer"),
])
def test_invalid_intrinsics(kwargs, message):
    with pytest.raises(InputError, match=message):
        CameraIntrinsics(**kwargs)


def test_intrinsics_from_json_and_toml(tmp_path):
    j = tmp_path / "k.json"
    j.write_text('{"fx": 580, "fy": 581, "cx": 320, "cy": 240}')
    k = CameraIntrinsics.from_file(j)
    assert (k.fx, k.fy, k.width) == (580.0, 581.0, 640)  # missing fields keep defaults
    t = tmp_path / "k.toml"
    t.write_text("[intrinsics]\nfx = 500\nfy = 500\ncx = 160\ncy = 120\nwidth = 320\nheight = 240\n")
    k = CameraIntrinsics.from_file(t)
    assert (k.width, k.height, k.cx) == (320, 240, 160.0)
    assert CameraIntrinsics.from_dict(k.to_dict()) == k


@pytest.mark.parametrize("name, content, message", [
    ("k.json", "{", "not valid JSON"),
    ("k.toml", "fx = = 1", "not valid TOML"),
    ("k.json", '{"focal": 500}', "unknown field"),
    ("k.json", '{"fx": "wide"}', "must be a number"),
    ("k.json", "[500, 500]", "expected a table"),
])
def test_bad_intrinsics_files_name_the_file(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(InputError, match=message) as info:
        CameraIntrinsics.from_file(path)
    assert str(path) in str(info.value)


def test_missing_intrinsics_file(tmp_path):
    with pytest.raises(InputError, match="cannot read intrinsics file"):
        CameraIntrinsics.from_file(tmp_path / "none.json")


def _frame(**kw):
    k = CameraIntrinsics(fx=10, fy=10, cx=3.5, cy=2.5, width=8, height=6)
    args = dict(rgb=np.zeros((6, 8, 3), np.uint8), depth_m=np.ones((6, 8), np.float32), t_s=1.5, index=0,
                intrinsics=k)
    args.update(kw)
    return RGBDFrame(**args)


def test_frame_is_immutable_and_validated():
    f = _frame()
    assert f.shape == (6, 8)
    with pytest.raises(ValueError):
        f.depth_m[0, 0] = 2.0  # arrays are read-only: frames are shared between threads
    with pytest.raises(ValueError, match="rgb must be"):
        _frame(rgb=np.zeros((6, 8, 3), np.float32))
    with pytest.raises(ValueError, match="depth_m must be"):
        _frame(depth_m=np.ones((6, 8), np.float64))
    with pytest.raises(ValueError, match="depth_m must be"):
        _frame(depth_m=np.ones((8, 6), np.float32))


def test_valid_depth_is_nonzero_depth():
    depth = np.ones((6, 8), np.float32)
    depth[0, :3] = 0
    assert int(_frame(depth_m=depth).valid_depth.sum()) == 45
