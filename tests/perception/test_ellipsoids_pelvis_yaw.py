"""A lower trunk too hidden to measure its yaw takes it from the pelvis band below (EllipsoidConfig.pelvis_yaw_parts)."""

import functools
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ellipsoid_render import kinect_noise, render, trunk  # noqa: E402

from kinect_io.body import Ellipsoid
from kinect_io.frames import CameraIntrinsics
from woz_console.perception.ellipsoids import EllipsoidConfig, fit_parts, pelvis_band_yaw
from woz_console.perception.trunk_facing import facing_normal, trunk_yaw_deg

INTR = CameraIntrinsics()
UP = np.array([0.0, -1.0, 0.0])


@functools.lru_cache(maxsize=None)
def _scene(yaw_deg, *, band_hidden=False, seed=3):
    """A lower trunk (3) over the lower body (8), both turned yaw_deg, forearms (6, 7) in front of the
    lower trunk hiding both ends of its rows, the visible window off its midline; band_hidden: hands
    also over the lower body's top band ends."""
    z = 2.4
    lt = trunk((0.0, 0.33, z), yaw_deg, radii=(0.08, 0.155, 0.115))
    lb = trunk((0.0, 0.71, z), yaw_deg, radii=(0.30, 0.16, 0.115))
    arm_l = Ellipsoid(np.array([-0.17, 0.33, z - 0.2]), np.array([0.13, 0.1, 0.05]), np.eye(3))
    arm_r = Ellipsoid(np.array([0.15, 0.33, z - 0.2]), np.array([0.15, 0.1, 0.05]), np.eye(3))
    items = [(3, lt, "cylinder"), (8, lb, "cylinder"), (6, arm_l), (7, arm_r)]
    if band_hidden:
        items += [(6, Ellipsoid(np.array([-0.17, 0.47, z - 0.18]), np.array([0.06, 0.09, 0.05]), np.eye(3))),
                  (7, Ellipsoid(np.array([0.17, 0.47, z - 0.18]), np.array([0.06, 0.09, 0.05]), np.eye(3)))]
    depth, lab = render(items)
    return kinect_noise(depth, np.random.default_rng(seed)), lab, lt


def _lower_yaw(depth, lab, config):
    fits, _ = fit_parts(depth, lab, INTR, config=config, up_cam=UP)
    e = fits["lower_trunk"]
    return trunk_yaw_deg(facing_normal(e, UP)[0], e.center_m, UP)


def test_pelvis_band_measures_the_yaw_of_a_lower_trunk_hidden_under_the_forearms():
    for yaw in (0.0, 8.0):
        depth, lab, lt = _scene(yaw)
        truth = trunk_yaw_deg(facing_normal(lt, UP)[0], lt.center_m, UP)
        own = _lower_yaw(depth, lab, EllipsoidConfig(pelvis_yaw_parts=()))
        pelvis = _lower_yaw(depth, lab, EllipsoidConfig())
        assert abs(own - truth) > 5.0, own  # guard: the sliver's own moments turn it (measured -14.4 for 0, -24.6 for -8)
        assert abs(pelvis - truth) < 2.0, pelvis  # measured 0.7 for 0, -6.8 for -8


def test_a_pelvis_band_whose_ends_are_hidden_too_leaves_the_moments():
    depth, lab, _ = _scene(0.0, band_hidden=True)
    est, n_band = pelvis_band_yaw(depth, lab, INTR, UP, band_m=0.10, depth_ratio=0.78)
    assert n_band > 0 and (not est or est.n_rows < 0.6 * n_band)
    own = _lower_yaw(depth, lab, EllipsoidConfig(pelvis_yaw_parts=()))
    assert _lower_yaw(depth, lab, EllipsoidConfig()) == own


def test_a_visible_lower_trunk_keeps_its_own_yaw():
    # forearms elsewhere: the lower trunk's rows are bounded by its own contour (no fallback)
    z = 2.4
    lt = trunk((0.0, 0.33, z), 8.0, radii=(0.08, 0.155, 0.115))
    lb = trunk((0.0, 0.71, z), -8.0, radii=(0.30, 0.16, 0.115))  # a pelvis turned otherwise is not consulted
    depth, lab = render([(3, lt, "cylinder"), (8, lb, "cylinder")])
    depth = kinect_noise(depth, np.random.default_rng(4))
    assert _lower_yaw(depth, lab, EllipsoidConfig()) == _lower_yaw(depth, lab, EllipsoidConfig(pelvis_yaw_parts=()))


def test_the_lower_trunk_feature_says_its_yaw_came_from_the_pelvis():
    from woz_console.perception.nisa_features import trunk_orientation

    depth, lab, _ = _scene(0.0)
    fits, _ = fit_parts(depth, lab, INTR, config=EllipsoidConfig(), up_cam=UP)
    f = trunk_orientation(fits["lower_trunk"], UP, name="lower trunk")
    assert f.value == "T" and "pelvis" in f.reason
    plain, _ = fit_parts(depth, lab, INTR, config=EllipsoidConfig(pelvis_yaw_parts=()), up_cam=UP)
    assert trunk_orientation(plain["lower_trunk"], UP, name="lower trunk").reason == ""
