"""A visible lower trunk takes the pelvis band's yaw when its own fit reads the same frontal plane within EllipsoidConfig.pelvis_visible_agree_deg."""

import functools
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ellipsoid_render import kinect_noise, render, trunk  # noqa: E402

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.ellipsoids import EllipsoidConfig, fit_parts
from woz_console.perception.trunk_facing import facing_normal, trunk_yaw_deg

INTR = CameraIntrinsics()
UP = np.array([0.0, -1.0, 0.0])
OFF = EllipsoidConfig(pelvis_visible_agree_deg=None)


@functools.lru_cache(maxsize=None)
def _scene(lower_yaw_deg, pelvis_yaw_deg, seed=5):
    """A lower trunk (3) over the lower body (8), no arm in front of either."""
    z = 2.4
    lt = trunk((0.0, 0.33, z), lower_yaw_deg, radii=(0.08, 0.155, 0.115))
    lb = trunk((0.0, 0.71, z), pelvis_yaw_deg, radii=(0.30, 0.16, 0.115))
    depth, lab = render([(3, lt, "cylinder"), (8, lb, "cylinder")])
    truth = tuple(trunk_yaw_deg(facing_normal(e, UP)[0], e.center_m, UP) for e in (lt, lb))
    return kinect_noise(depth, np.random.default_rng(seed)), lab, truth


def _lower(depth, lab, config):
    fits, _ = fit_parts(depth, lab, INTR, config=config, up_cam=UP)
    e = fits["lower_trunk"]
    return e, trunk_yaw_deg(facing_normal(e, UP)[0], e.center_m, UP)


def test_a_visible_lower_trunk_within_the_tolerance_takes_the_pelvis_band_yaw():
    # the lower trunk turned 6 deg, its pelvis 1 deg: within 8 deg, the band's
    depth, lab, (lower, pelvis) = _scene(6.0, 1.0)
    own_e, own = _lower(depth, lab, OFF)
    assert abs(own - lower) < 1.5 and getattr(own_e, "note", "") == ""  # guard: off = its own fit
    e, y = _lower(depth, lab, EllipsoidConfig())
    assert abs(y - pelvis) < 1.0, (y, pelvis)
    assert "pelvis band" in e.note and "its own fit agrees" in e.note


def test_a_visible_lower_trunk_turned_otherwise_than_its_pelvis_keeps_its_own_yaw():
    # 12 deg apart (past 8): the two are not one frontal plane; nothing changes
    depth, lab, _ = _scene(8.0, -4.0)
    assert _lower(depth, lab, EllipsoidConfig())[1] == _lower(depth, lab, OFF)[1]


def test_seeded_synthetic_round_trip_lower_trunk_class():
    # tuning seed 4, hold 7 (arms at the sides, leaning forward, 3.4 m), ground-truth labels:
    # true lower-trunk yaw -0.3 deg (T); its own fit read -5.3 (N), the band 0.0
    from seeded_trunk_class import trunk_classes

    gt, classes = trunk_classes(4, 1650, "lower_trunk", (OFF, EllipsoidConfig()))
    assert gt.lower_trunk == "T" and gt.arm_config == "at_sides"
    assert classes == ["N", "T"], classes


def test_a_visible_lower_trunk_whose_moments_read_far_off_takes_the_band_when_its_profile_agrees():
    # the pipeline's labels can turn a lower trunk's moments by tens of degrees (tuning seed 17,
    # hands behind the back at 3.0 m: moments 36.2, its own 21-row profile -7.8, the band -9.4
    # on 16 of 18 rows, truth -9.3): stand-in here, its fit turned 30 deg off
    from woz_console.perception.ellipsoids import _with_pelvis_yaw
    from woz_console.perception.trunk_facing import rotate_about_vertical

    depth, lab, (lower, pelvis) = _scene(-4.0, -5.0)
    fits, _ = fit_parts(depth, lab, INTR, config=OFF, up_cam=UP)
    off = rotate_about_vertical(fits["lower_trunk"], UP, 30.0)
    cfg = EllipsoidConfig()
    out = _with_pelvis_yaw(off, depth, lab, INTR, UP, "lower_trunk", cfg, visible_agree_deg=8.0)
    y = trunk_yaw_deg(facing_normal(out, UP)[0], out.center_m, UP)
    assert abs(y - pelvis) < 1.0 and "profile agrees" in out.note, (y, out.note)
    # without the profile's agreement rule, the far-off fit stands
    no_agree = EllipsoidConfig(pelvis_agree_deg=None)
    assert _with_pelvis_yaw(off, depth, lab, INTR, UP, "lower_trunk", no_agree, visible_agree_deg=8.0) is off
