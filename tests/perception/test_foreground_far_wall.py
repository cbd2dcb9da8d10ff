"""A person standing 0.3 m in front of the room's far wall is separated from it: the wall's readings are removed (FloorPlane.far_wall)."""

import dataclasses

import numpy as np
import pytest

from kinect_io.synthetic import evaluation_scenarios
from p1_constructed_scene import Scene, person
from woz_console.perception.floor_plane import FloorPlane, _far_wall, fit_floor_plane
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig

CFG = SegmentationConfig()
NO_REMOVAL = dataclasses.replace(CFG, foreground=dataclasses.replace(CFG.foreground, far_wall_sigmas=0.0))


@pytest.fixture(scope="module")
def reach_frame():
    # Tuning seed 12 --poses 30 hold 17 (reach towards the robot at 3.4 m, t = 126 s): the
    # person (median depth 3.3 m) joins the back wall (3.55 m) at both edge thresholds.
    ev = evaluation_scenarios(seed=12, n_poses=30, per_person=5)
    return ev.open(realtime=False).read_frame(3780)


def test_a_person_in_front_of_the_far_wall_is_found(reach_frame):
    fit = fit_floor_plane(reach_frame.depth_m, reach_frame.intrinsics, config=CFG.floor)
    assert isinstance(fit, FloorPlane) and fit.far_wall is not None, fit
    assert 3.45 < fit.far_wall[3] < 3.7, fit.far_wall  # the back wall, not the person's front
    fg = extract_foreground(reach_frame, config=CFG, floor=fit)
    assert fg.found, fg.reason
    truth = reach_frame.ground_truth.labels > 0
    iou = (fg.mask & truth).sum() / (fg.mask | truth).sum()
    assert iou > 0.8, iou
    # (so the test can fail: without the removal the person and the wall are one component)
    assert not extract_foreground(reach_frame, config=NO_REMOVAL, floor=fit).found


def test_the_full_resolution_growth_keeps_out_of_the_far_wall(reach_frame):
    """(ForegroundConfig.grow_full_resolution): grown through the same flank, without the wall's
    removal at full resolution the person took in the wall around them (IoU 0.28)."""
    grow = dataclasses.replace(CFG, foreground=dataclasses.replace(CFG.foreground, grow_full_resolution=True))
    fit = fit_floor_plane(reach_frame.depth_m, reach_frame.intrinsics, config=CFG.floor)
    fg = extract_foreground(reach_frame, config=grow, floor=fit)
    assert fg.found, fg.reason
    truth = reach_frame.ground_truth.labels > 0
    assert (fg.mask & truth).sum() / (fg.mask | truth).sum() > 0.8


def test_a_cabinet_front_with_the_wall_behind_it_is_no_far_wall():
    sc = Scene()
    sc.room(wall_m=3.6)
    person(sc, dist_m=2.2, lateral_m=-0.6)
    sc.rect(0.2, 1.6, 0.0, 1.4, 2.6, (120, 90, 60), 0)  # a cabinet, the wall 1 m behind it around it
    frame = sc.frame(noise_m=0.002, seed=3)
    fit = fit_floor_plane(frame.depth_m, frame.intrinsics, config=CFG.floor)
    assert isinstance(fit, FloorPlane) and fit.far_wall is not None
    assert abs(fit.far_wall[3] - 3.6) < 0.05, fit.far_wall  # the room's wall bounds it
    cabinet = (np.array([0.0, 0.0, 1.0]), 2.6)
    assert _far_wall(frame.depth_m, frame.intrinsics, cabinet, CFG.floor) is None
    fg = extract_foreground(frame, config=CFG, floor=fit)
    assert fg.found, fg.reason
    assert fg.mask.sum() == extract_foreground(frame, config=NO_REMOVAL, floor=fit).mask.sum()


def test_the_folded_margin_is_the_noise_models():
    # on_far_wall folds "k sigma_axial(z) + one disparity step(z) in front of the wall, or behind
    # it" into one quadratic in z; it must stay kinect_noise's model (a change to the model
    # would otherwise leave the fold behind). Rays 20-40 deg off the wall's normal, z 0.5-4.5 m.
    from woz_console.perception.foreground_growth import on_far_wall
    from woz_console.perception.kinect_noise import kinect_axial_sigma_m, kinect_disparity_step_m

    rng = np.random.default_rng(3)
    fg = CFG.foreground
    z = rng.uniform(0.5, 4.5, (200, 200)).astype(np.float32)
    z[::7, ::5] = 0.0  # no reading
    ray = rng.uniform(np.cos(np.radians(40)), np.cos(np.radians(20)), z.shape).astype(np.float32)
    for offset_m in (1.5, 3.0, 3.55):
        got = on_far_wall(z, ray, offset_m, fg)
        z64 = z.astype(np.float64)
        margin = fg.far_wall_sigmas * kinect_axial_sigma_m(z64) + kinect_disparity_step_m(z64, fg)
        want = (z64 * ray - offset_m > -margin) & (z > 0)
        near = np.abs(z64 * ray - offset_m + margin) < 1e-4  # (float32 rounding at the boundary)
        assert np.array_equal(got[~near], want[~near]), offset_m
        assert want.any() and (~want).any()
