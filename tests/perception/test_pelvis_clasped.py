"""Hands clasped in front of the belly: a lower trunk with a few rows left bounded by its own contour still takes the pelvis band's yaw (EllipsoidConfig.pelvis_yaw_when_profiled)."""

import functools
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ellipsoid_render import kinect_noise, render, trunk  # noqa: E402

from kinect_io.body import Ellipsoid
from kinect_io.frames import CameraIntrinsics
from woz_console.perception.ellipsoid_config import OCCLUDERS
from woz_console.perception.ellipsoids import EllipsoidConfig, fit_parts
from woz_console.perception.nisa_features import trunk_orientation
from woz_console.perception.trunk_facing import facing_normal, front_profile_yaw, trunk_yaw_deg

INTR = CameraIntrinsics()
UP = np.array([0.0, -1.0, 0.0])


@functools.lru_cache(maxsize=None)
def _clasped(yaw_deg):
    """A lower trunk (3) over the lower body (8), both turned yaw_deg; forearms (6, 7) in front of
    it hide the ends of its upper rows, its bottom rows stay bounded by its own contour."""
    z = 2.4
    lt = trunk((0.0, 0.33, z), yaw_deg, radii=(0.08, 0.155, 0.115))
    lb = trunk((0.0, 0.71, z), yaw_deg, radii=(0.30, 0.16, 0.115))
    arm_l = Ellipsoid(np.array([-0.12, 0.31, z - 0.2]), np.array([0.13, 0.06, 0.05]), np.eye(3))
    arm_r = Ellipsoid(np.array([0.19, 0.31, z - 0.2]), np.array([0.15, 0.06, 0.05]), np.eye(3))
    depth, lab = render([(3, lt, "cylinder"), (8, lb, "cylinder"), (6, arm_l), (7, arm_r)])
    return kinect_noise(depth, np.random.default_rng(3)), lab, lt


def _lower(depth, lab, config):
    fits, _ = fit_parts(depth, lab, INTR, config=config, up_cam=UP)
    e = fits["lower_trunk"]
    return e, trunk_yaw_deg(facing_normal(e, UP)[0], e.center_m, UP)


def test_a_profiled_lower_trunk_under_clasped_hands_takes_the_pelvis_band_yaw():
    for yaw in (0.0, -8.0):
        depth, lab, lt = _clasped(yaw)
        truth = trunk_yaw_deg(facing_normal(lt, UP)[0], lt.center_m, UP)
        # guard: the scene is the case meant -- its own rows gave a front profile
        assert front_profile_yaw(depth, lab, 3, INTR, UP, occluders=OCCLUDERS["lower_trunk"], depth_ratio=0.78)
        e, y = _lower(depth, lab, EllipsoidConfig())
        assert "pelvis band" in getattr(e, "note", "") and "most of its own rows" in e.note
        assert abs(y - truth) < 1.5, (y, truth)  # measured 0.43 for 0, 8.53 for 8
        f = trunk_orientation(e, UP, name="lower trunk")
        assert "pelvis band" in f.reason
        own, _ = _lower(depth, lab, EllipsoidConfig(pelvis_yaw_when_profiled=False))
        assert getattr(own, "note", "") == ""  # off: the trunk's own profile and moments


def test_a_pelvis_band_with_few_rows_counts_only_when_the_trunks_own_profile_agrees():
    from woz_console.perception.ellipsoids import _with_pelvis_yaw

    depth, lab, lt = _clasped(-8.0)
    fits, _ = fit_parts(depth, lab, INTR, config=EllipsoidConfig(pelvis_yaw_parts=()), up_cam=UP)
    e = fits["lower_trunk"]
    # every band row share is "too few" and the fit's tolerance is off: the agreement test decides
    alone = dict(pelvis_min_row_share=1.01, pelvis_hidden_agree_deg=None, pelvis_midline_band=False)
    strict = EllipsoidConfig(pelvis_agree_deg=None, **alone)
    assert _with_pelvis_yaw(e, depth, lab, INTR, UP, "lower_trunk", strict) is e
    agree = EllipsoidConfig(pelvis_agree_deg=5.0, **alone)
    noted = _with_pelvis_yaw(e, depth, lab, INTR, UP, "lower_trunk", agree)
    assert "agrees" in getattr(noted, "note", "")
    # a trunk whose own rows read far from the band (here: the lower trunk turned otherwise) keeps its fit
    z = 2.4
    other = trunk((0.0, 0.33, z), 8.0, radii=(0.08, 0.155, 0.115))
    lb = trunk((0.0, 0.71, z), -8.0, radii=(0.30, 0.16, 0.115))
    d2, l2 = render([(3, other, "cylinder"), (8, lb, "cylinder")])
    d2 = kinect_noise(d2, np.random.default_rng(5))
    f2, _ = fit_parts(d2, l2, INTR, config=EllipsoidConfig(pelvis_yaw_parts=()), up_cam=UP)
    assert _with_pelvis_yaw(f2["lower_trunk"], d2, l2, INTR, UP, "lower_trunk", agree) is f2["lower_trunk"]
