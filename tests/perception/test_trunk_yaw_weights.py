"""ellipsoids: where the trunk's moment yaw and its front-profile yaw are combined."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ellipsoid_render import kinect_noise, render, trunk  # noqa: E402

from kinect_io.frames import CameraIntrinsics  # noqa: E402
from woz_console.perception.ellipsoids import EllipsoidConfig, _with_profile_yaw  # noqa: E402
from woz_console.perception.trunk_facing import (facing_normal, front_profile_yaw,  # noqa: E402
                                                 rotate_about_vertical, trunk_yaw_deg)

INTR = CameraIntrinsics()
UP = np.array([0.0, -1.0, 0.0])
ARMS = (4, 5, 6, 7)


def _yaw(e):
    return trunk_yaw_deg(facing_normal(e, UP)[0], e.center_m, UP)


def test_profile_corrects_moments_read_beyond_its_range():
    # A trunk turned ~8 deg whose moments (corrupted, e.g. by hands on the hips) read 25 deg:
    # with EllipsoidConfig.profile_moment_range_deg = 30 the profile (within its 20 deg range)
    # still enters the mean; with None (the default: only within 20 deg), or moments beyond
    # that range (35 deg), the moments alone.
    ut = trunk((0.05, 0.0, 2.2), 9.0, radii=(0.22, 0.17, 0.12))
    depth, lab = render([(2, ut, "cylinder")])
    depth = kinect_noise(depth, np.random.default_rng(3))
    prof = front_profile_yaw(depth, lab, 2, INTR, UP, occluders=ARMS, depth_ratio=0.75)
    truth = _yaw(ut)
    assert abs(truth) > 6.0
    assert prof and abs(prof.yaw_deg - truth) < 3.0
    moments = 25.0 * np.sign(truth)
    e = rotate_about_vertical(ut, UP, moments - truth)
    assert _yaw(e) == pytest.approx(moments, abs=1e-6)
    wide = EllipsoidConfig(profile_moment_range_deg=30.0)
    got = _yaw(_with_profile_yaw(e, depth, lab, 2, INTR, UP, "upper_trunk", wide))
    assert got == pytest.approx(0.5 * (moments + prof.yaw_deg), abs=1e-6)
    off = EllipsoidConfig()
    assert _yaw(_with_profile_yaw(e, depth, lab, 2, INTR, UP, "upper_trunk", off)) == pytest.approx(moments, abs=1e-6)
    far = rotate_about_vertical(ut, UP, 35.0 * np.sign(truth) - truth)
    got_far = _yaw(_with_profile_yaw(far, depth, lab, 2, INTR, UP, "upper_trunk", wide))
    assert got_far == pytest.approx(35.0 * np.sign(truth), abs=1e-6)
