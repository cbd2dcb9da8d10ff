"""The floor plane seen only as a strip meeting the walls: its tilt pinned by the walls' verticality."""

import dataclasses
import math

import numpy as np
import pytest

from kinect_io.synthetic import evaluation_scenarios
from woz_console.perception.floor_plane import FloorPlane, _wall_plane, fit_floor_plane
from woz_console.perception.segmentation_config import SegmentationConfig

CFG = SegmentationConfig()


@pytest.fixture(scope="module")
def strip_frame():
    # Tuning seed 11, person 5's start pose at 2.6 m: a camera 1.28 m high pitched up 5.5 deg
    # sees only a few rows of floor at 3.3 m. Without the wall the fit took a plane through the
    # wall-floor junction tilted 9 deg and 0.74 m too high (the person's legs then fell below
    # it, their visible height failed the person test and holds 24-29 were never found).
    ev = evaluation_scenarios(seed=11, n_poses=30, per_person=5)
    src = ev.open()
    return src.read_frame(int(175.5 * src.nominal_fps))


def _errors(fit, frame):
    ex = frame.ground_truth.extra
    ang = math.degrees(math.acos(min(1.0, float(np.dot(fit.up_cam, ex["up_cam"])))))
    return ang, abs(fit.camera_height_m - ex["camera_height_m"])


def test_the_wall_pins_the_tilt_of_a_floor_strip(strip_frame):
    fit = fit_floor_plane(strip_frame.depth_m, strip_frame.intrinsics, config=CFG.floor)
    assert isinstance(fit, FloorPlane), fit
    ang, dh = _errors(fit, strip_frame)
    assert ang < 2.0 and dh < 0.15, (ang, dh)
    # the same frame without the wall reference: the junction plane (what the test guards)
    off = dataclasses.replace(CFG.floor, wall_reference=False)
    fit0 = fit_floor_plane(strip_frame.depth_m, strip_frame.intrinsics, config=off)
    ang0, dh0 = _errors(fit0, strip_frame)
    assert ang0 > 5.0 or dh0 > 0.3


def test_the_wall_normal_is_horizontal(strip_frame):
    plane = _wall_plane(strip_frame.depth_m, strip_frame.intrinsics, CFG.floor)
    assert plane is not None
    w = plane[0]
    up = np.asarray(strip_frame.ground_truth.extra["up_cam"])
    assert abs(math.degrees(math.asin(abs(float(w @ up))))) < 1.0


def test_no_wall_reference_from_a_few_objects_at_one_depth():
    # Separate boxes at the same depth with nothing between them are no wall: a constant-depth
    # 'plane' through them has many inliers but is no one surface.
    from kinect_io.frames import CameraIntrinsics

    intr = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    depth = np.zeros((480, 640), np.float32)
    for u0 in (20, 240, 460):
        depth[40:440, u0:u0 + 120] = 3.5  # three cabinets 0.8 m wide, 2.7 m tall, 1.5 m apart
    assert _wall_plane(depth, intr, CFG.floor) is None
    depth[40:440, 20:580] = 3.5  # one wall
    plane = _wall_plane(depth, intr, CFG.floor)
    assert plane is not None and abs(abs(plane[0][2]) - 1.0) < 1e-3
