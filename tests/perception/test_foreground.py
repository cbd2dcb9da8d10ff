"""Step 1 (paper II-C): depth foreground finds one person, reports several / nobody, fits the floor."""

import math

import numpy as np
import pytest

from p1_constructed_scene import Scene, person, person_frame
from woz_console.perception.foreground import FloorPlane, extract_foreground, fit_floor_plane
from woz_console.perception.segmentation_config import SegmentationConfig

CFG = SegmentationConfig()


def _iou(a, b):
    return (a & b).sum() / max(1, (a | b).sum())


@pytest.mark.parametrize("dist_m", [1.2, 2.0, 3.4])
def test_one_person_is_found_and_the_floor_is_not_part_of_it(dist_m):
    frame, truth = person_frame(dist_m=dist_m, noise_m=0.002)
    fg = extract_foreground(frame, config=CFG)
    assert fg.found, fg.reason
    assert fg.n_people == 1
    assert abs(fg.person_depth_m - dist_m) < 0.1
    assert _iou(fg.mask, truth > 0) > 0.9
    # The beige floor is inside the skin range and touches the feet: it must not leak in.
    assert (fg.mask & (truth == 0)).sum() < 0.03 * (truth > 0).sum()


def test_two_people_are_reported_not_picked():
    frame, _ = person_frame(dist_m=2.0, lateral_m=-0.6, extra_people=((0.7, 2.6),))
    fg = extract_foreground(frame, config=CFG)
    assert not fg.found
    assert fg.n_people == 2
    assert "no single person" in fg.reason
    assert len(fg.person_boxes) == 2
    assert fg.mask.any()  # every person-like component, for inspection


def test_empty_room_is_nobody():
    sc = Scene()
    sc.room()
    fg = extract_foreground(sc.frame(), config=CFG)
    assert not fg.found and fg.n_people == 0
    assert "nobody" in fg.reason
    assert not fg.mask.any()


def test_flat_topped_furniture_is_not_a_person():
    sc = Scene()
    sc.room()
    sc.rect(-0.3, 0.3, 0.0, 1.3, 2.5, (120, 80, 40), 0)  # a cabinet, person-sized but no head
    fg = extract_foreground(sc.frame(), config=CFG)
    assert not fg.found and fg.n_people == 0


def test_background_model_removes_a_static_person_shaped_object():
    frame, _ = person_frame(dist_m=2.5)
    fg = extract_foreground(frame, config=CFG, background=frame.depth_m.copy())
    assert not fg.found


@pytest.mark.parametrize("pitch_deg", [0.0, 8.0])
def test_floor_plane_gives_gravity_and_camera_height(pitch_deg):
    frame, truth = person_frame(dist_m=2.5, pitch_deg=pitch_deg, cam_height_m=1.15, noise_m=0.002)
    fit = fit_floor_plane(frame.depth_m, frame.intrinsics, config=CFG.floor, exclude=truth > 0)
    assert isinstance(fit, FloorPlane), fit
    p = math.radians(pitch_deg)
    up_true = np.array([0.0, -math.cos(p), -math.sin(p)])  # world up seen by a camera pitched down
    ang = math.degrees(math.acos(float(np.clip(np.dot(fit.up_cam, up_true), -1, 1))))
    assert ang < 1.0
    assert abs(fit.camera_height_m - 1.15) < 0.03


def test_no_floor_in_view_is_a_failure_value():
    sc = Scene()
    depth = np.zeros((480, 640), np.float32)
    fit = fit_floor_plane(depth, sc.intr, config=CFG.floor)
    assert not fit and "too few" in fit.reason


def test_a_floor_seen_only_far_behind_does_not_judge_a_nearer_persons_height():
    # A floor fitted on a strip 3.0-3.6 m out has an uncertain tilt; extrapolated to a person at
    # 1.8 m it puts their head too low. The person-top test then must not use it (it did, and
    # the person vanished for whole holds).
    import dataclasses

    frame, _ = person_frame(dist_m=1.8)
    a = math.radians(22.0)
    n = np.array([0.0, -math.cos(a), math.sin(a)])
    support = np.array([[x, 1.4, z] for x in (-1.0, 0.0, 1.0) for z in (3.0, 3.3, 3.6)])
    floor = FloorPlane(tuple(n), float(-(n @ support[4])), 100, 0.6, support)
    assert extract_foreground(frame, config=CFG, floor=floor).found
    always = dataclasses.replace(CFG, foreground=dataclasses.replace(CFG.foreground, floor_top_extrapolation_m=10.0))
    assert not extract_foreground(frame, config=always, floor=floor).found
