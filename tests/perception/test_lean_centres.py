"""Trunk centres for the lean [II-G]: a chest facing the camera keeps its centre without its grazing rims."""

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ellipsoid_render import kinect_noise, render, trunk  # noqa: E402

from kinect_io.body import PART_LABELS
from kinect_io.frames import CameraIntrinsics
from woz_console.perception.ellipsoids import EllipsoidConfig, fit_parts
from woz_console.perception.nisa_features import lean_from_centres

INTR = CameraIntrinsics()
UP = np.array([0.0, -1.0, 0.0])
UT, LT = int(PART_LABELS["upper_trunk"]), int(PART_LABELS["lower_trunk"])
MEASURED = dataclasses.replace(EllipsoidConfig(), anthropometric_centre_parts=())


def _torso(z, yaw_deg, rim_px, seed):
    """An upright torso facing the camera (turned yaw_deg): an upper trunk (chest breadth 0.17,
    depth 0.75 x breadth, ANSUR II) above a lower trunk (0.155, 0.78 x), the upper trunk's
    outermost rim_px columns of every row lost (as a Kinect loses grazing readings, or the
    segmentation gives them to the arms beside the chest). Returns (depth, labels, upper, lower)."""
    up = trunk((0.0, -0.05, z), yaw_deg, radii=(0.2, 0.17, 0.75 * 0.17))
    lo = trunk((0.0, 0.25, z), yaw_deg, radii=(0.1, 0.155, 0.78 * 0.155))
    # the lower trunk's long axis is its breadth (a short, wide band): its radii sorted
    depth, lab = render([(UT, up, "cylinder"), (LT, lo, "cylinder")])
    depth = kinect_noise(depth, np.random.default_rng(seed))
    if rim_px:
        for r in np.nonzero((lab == UT).any(axis=1))[0]:
            cols = np.nonzero(lab[r] == UT)[0]
            lab[r, cols[:rim_px]] = 0
            lab[r, cols[-rim_px:]] = 0
    return depth, lab, up, lo


@pytest.mark.parametrize("z", [1.5, 3.0])
def test_chest_without_its_rims_keeps_its_centre_and_the_lean_upright(z):
    # 2 px a side lost: the measured depth extent put the centre 2.5-3.6 cm too near and the
    # lean 3-6.5 deg forward; the anthropometric depth at the measured breadth halves both
    # (the breadth itself is under-read by the lost columns)
    depth, lab, up, _ = _torso(z, 0.0, 2, seed=int(10 * z))
    fits, _ = fit_parts(depth, lab, INTR, up_cam=UP)
    old, _ = fit_parts(depth, lab, INTR, up_cam=UP, config=MEASURED)
    err = abs(fits["upper_trunk"].center_m[2] - up.center_m[2])
    err_measured = abs(old["upper_trunk"].center_m[2] - up.center_m[2])
    assert err < 0.55 * err_measured
    lean = lean_from_centres(fits["upper_trunk"].center_m, fits["lower_trunk"].center_m, UP)
    lean_measured = lean_from_centres(old["upper_trunk"].center_m, old["lower_trunk"].center_m, UP)
    assert lean.value == "upright" and abs(lean.measure_deg) < 3.0
    assert lean_measured.measure_deg > lean.measure_deg + 1.5  # forward without it


def test_turned_chest_keeps_the_measured_depth():
    # turned past the profile's small-yaw range a flank faces the camera: the measured extent stands
    depth, lab, _, _ = _torso(2.5, 30.0, 0, seed=3)
    fits, _ = fit_parts(depth, lab, INTR, up_cam=UP)
    old, _ = fit_parts(depth, lab, INTR, up_cam=UP, config=MEASURED)
    assert np.array_equal(fits["upper_trunk"].center_m, old["upper_trunk"].center_m)


def test_shape_and_yaw_are_the_measured_fits():
    depth, lab, _, _ = _torso(2.0, 8.0, 2, seed=5)
    fits, _ = fit_parts(depth, lab, INTR, up_cam=UP)
    old, _ = fit_parts(depth, lab, INTR, up_cam=UP, config=MEASURED)
    assert np.allclose(fits["upper_trunk"].R, old["upper_trunk"].R)
    assert np.allclose(fits["upper_trunk"].radii_m, old["upper_trunk"].radii_m)
    assert np.array_equal(fits["lower_trunk"].center_m, old["lower_trunk"].center_m)
