"""Step 1 (paper II-C): depth foreground finds one person, reports several / nobody, fits the floor."""

import math

import numpy as np
import pytest

from p1_constructed_scene import Scene, forearm_line, person, person_frame
from woz_console.perception.floor_plane import FloorPlane, fit_floor_plane
from woz_console.perception.foreground import extract_foreground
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


def test_percentile_and_median_match_numpy():
    from woz_console.perception.partial_sort import median, percentile

    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 10, 501):
        for dtype in (np.float32, np.float64):
            x = rng.normal(2.0, 0.5, n).astype(dtype)
            for q in (0, 5, 37.5, 50, 90, 95, 99, 100):
                assert percentile(x, q) == pytest.approx(float(np.percentile(x, q)), rel=1e-6, abs=1e-7), (n, q)
            assert median(x) == pytest.approx(float(np.median(x)), rel=1e-6, abs=1e-7)


def test_track_floor_keeps_the_plane_while_it_fits_and_refits_when_the_camera_moves():
    import dataclasses

    from woz_console.perception.floor_plane import FloorTrack, track_floor

    cfg = CFG.floor
    f0, _ = person_frame(dist_m=2.5, cam_height_m=1.15, noise_m=0.002, t_s=0.0)
    tr = track_floor(FloorTrack(), f0, config=cfg)
    assert tr.n_fits == 1 and tr.plane is not None
    # The same scene a moment later (fresh noise): the cached plane still explains it.
    f1, _ = person_frame(dist_m=2.5, cam_height_m=1.15, noise_m=0.002, t_s=0.3)
    tr1 = track_floor(tr, f1, config=cfg)
    assert tr1 is tr
    # The robot re-pitched its camera by 4 deg: refitted in that very frame, to the new vertical.
    f2, _ = person_frame(dist_m=2.5, cam_height_m=1.15, pitch_deg=4.0, noise_m=0.002, t_s=0.4)
    tr2 = track_floor(tr1, f2, config=cfg)
    assert tr2.n_fits == 2
    p = math.radians(4.0)
    up_true = np.array([0.0, -math.cos(p), -math.sin(p)])
    assert math.degrees(math.acos(float(np.clip(np.dot(tr2.plane.up_cam, up_true), -1, 1)))) < 1.0
    # A static camera still gets a fresh fit on the schedule, and when the clock goes back.
    late = dataclasses.replace(f2, t_s=0.45 + cfg.refit_after_s)
    assert track_floor(tr2, late, config=cfg).n_fits == 3
    back = dataclasses.replace(f2, t_s=0.1)
    assert track_floor(tr2, back, config=cfg).n_fits == 3
    # A failed fit is carried too (no refit every frame), and tells extract_foreground "no floor".
    empty = dataclasses.replace(f0, depth_m=np.zeros_like(f0.depth_m))
    tf = track_floor(FloorTrack(), empty, config=cfg)
    assert tf.plane is None and track_floor(tf, dataclasses.replace(empty, t_s=0.5), config=cfg) is tf
    fg = extract_foreground(f0, config=CFG, floor=tf.fit)
    assert fg.floor_plane is None


def test_a_person_on_part_of_the_floor_does_not_force_a_refit():
    from woz_console.perception.floor_plane import FloorTrack, track_floor

    sc = Scene(cam_height_m=1.2)
    sc.room()
    tr = track_floor(FloorTrack(), sc.frame(t_s=0.0, noise_m=0.002), config=CFG.floor)
    assert tr.plane is not None
    frame, _ = person_frame(dist_m=2.0, noise_m=0.002, t_s=0.2)  # walks in, feet on the floor
    assert track_floor(tr, frame, config=CFG.floor) is tr


def test_a_floor_seen_only_as_a_far_strip_by_a_camera_pitched_up_keeps_its_tilt():
    # Pitched up 6 deg, the camera sees the floor only 3.6-4.5 m out. The levellest-in-camera
    # RANSAC choice is then ~the camera's pitch off; the least-squares rounds must remove it
    # (they did not with 2 rounds of <= 3 deg: 3.0 deg off, camera height 0.19 m off).
    frame, truth = person_frame(dist_m=2.0, pitch_deg=-6.0, cam_height_m=1.2, noise_m=0.002)
    fit = fit_floor_plane(frame.depth_m, frame.intrinsics, config=CFG.floor, exclude=truth > 0)
    assert isinstance(fit, FloorPlane), fit
    p = math.radians(-6.0)
    up_true = np.array([0.0, -math.cos(p), -math.sin(p)])
    assert math.degrees(math.acos(float(np.clip(np.dot(fit.up_cam, up_true), -1, 1)))) < 1.5
    assert abs(fit.camera_height_m - 1.2) < 0.1


def _stepped_depth(seed: int, shape=(60, 80)) -> np.ndarray:
    """Seeded depth with surfaces at several depths, sensor noise, no-reading holes and out-of-range pixels."""
    rng = np.random.default_rng(seed)
    z = np.full(shape, 3.5, np.float32)
    z[10:50, 20:45] = 2.0
    z[25:40, 30:70] = 1.4
    z += rng.normal(0.0, 0.01, shape).astype(np.float32)
    z[rng.random(shape) < 0.05] = 0.0
    z[:3, :] = 4.5
    return z


def test_edge_free_is_the_plain_neighbour_rule():
    """_edge_free (cv2, in place) = valid pixels with no 4-neighbour across a depth step, as formulated directly."""
    from woz_console.perception.foreground import _edge_free
    from woz_console.perception.kinect_noise import kinect_edge_threshold_m

    cfg = CFG.foreground
    for seed in range(5):
        z = _stepped_depth(seed)
        valid = (z > cfg.min_depth_m) & (z < cfg.max_depth_m)
        thr = kinect_edge_threshold_m(z.copy(), cfg)
        want = valid.copy()
        ex = (np.abs(np.diff(z, axis=1)) > np.minimum(thr[:, 1:], thr[:, :-1])) & valid[:, 1:] & valid[:, :-1]
        want[:, 1:] &= ~ex
        want[:, :-1] &= ~ex
        ey = (np.abs(np.diff(z, axis=0)) > np.minimum(thr[1:, :], thr[:-1, :])) & valid[1:, :] & valid[:-1, :]
        want[1:, :] &= ~ey
        want[:-1, :] &= ~ey
        got = _edge_free(z, valid, cfg)
        assert got.dtype == bool and np.array_equal(got, want), seed
        assert 0 < got.sum() < valid.sum()  # (the steps do cut pixels)


def test_refine_full_keeps_pixels_at_the_components_depth_and_enclosed_holes():
    """The full-resolution refinement (cv2 masks) = the rule written out in numpy: inside the grown
    coarse mask, a reading within 1.5 edge steps of the neighbouring component depth and above the
    floor, plus no-reading pixels the 3x3 closing encloses."""
    from kinect_io.frames import CameraIntrinsics
    from refine_reference import plain_refine
    from woz_console.perception.foreground import _refine_full

    cfg = CFG.foreground
    intr = CameraIntrinsics(fx=525.0, fy=525.0, cx=39.5, cy=29.5, width=80, height=60)
    floor = FloorPlane((0.0, -1.0, 0.0), 1.0, 100)
    for seed in range(4):
        depth = _stepped_depth(seed)
        z_ds = np.ascontiguousarray(depth[::2, ::2])
        labels = np.zeros(z_ds.shape, np.int32)
        labels[6:19, 11:34] = 3  # the near surface's coarse component (and some of its border)
        got, (fy0, fx0) = _refine_full(labels, [3], depth, z_ds, 2, cfg, floor, intr, (6, 11, 19, 34))
        want, at = plain_refine(labels, depth, z_ds, cfg, floor, intr, (6, 11, 19, 34))
        assert (fy0, fx0) == at == (10, 20)
        d = depth[fy0:fy0 + want.shape[0], fx0:fx0 + want.shape[1]]
        assert got.dtype == bool and got.shape == want.shape
        assert np.array_equal(got, want), seed
        assert want.sum() > 100 and (want & (d == 0)).any()  # (kept readings and enclosed holes both occur)


def test_a_headless_person_sized_object_beside_a_person_is_not_a_second_person():
    # A rounded (not flat) cabinet, person-sized, beside the person: it passes the size and
    # flatness tests, and without the head test the frame read "2 people in range".
    sc = Scene()
    sc.room()
    sc.rect(0.8, 1.6, 0.0, 1.8, 3.0, (150, 100, 60), 0, round_m=0.2)
    person(sc, dist_m=2.0, lateral_m=-0.4)
    fg = extract_foreground(sc.frame(), config=CFG)
    assert fg.found and fg.n_people == 1, fg.reason
    assert abs(fg.person_depth_m - 2.0) < 0.1
    # ... and without the person it is what the foreground reports, as before (one component:
    # initialisation then finds no face in it).
    sc2 = Scene()
    sc2.room()
    sc2.rect(0.8, 1.6, 0.0, 1.8, 3.0, (150, 100, 60), 0, round_m=0.2)
    sc2.rect(-1.6, -0.8, 0.0, 1.8, 3.0, (150, 100, 60), 0, round_m=0.2)
    fg2 = extract_foreground(sc2.frame(), config=CFG)
    assert fg2.n_people == 2  # no component has a head: all stay, reported as several


@pytest.mark.parametrize("dist_m", [2.0, 2.8])
def test_a_thin_hand_past_a_reading_gap_stays_the_persons(dist_m):
    """A hand hanging below the forearm, 3 px thin, joined to it across a row with no readings
    (the Kinect loses a wrist seen edge-on): on the downsampled grid it is eroded away by the edge
    test; the full-resolution growth keeps it, and takes neither the wall behind nor the floor."""
    from kinect_io.body import PartLabel

    sc = Scene()
    sc.room(wall_m=3.6)
    person(sc, dist_m=dist_m, arms="sides")
    H = 1.75
    xs, tip = forearm_line(H)  # the left forearm's centre line and hand tip (person(), arms="sides")
    wrist = tip + 0.02 * H
    hand = np.zeros(sc.depth.shape, bool)
    u = int(round(sc.project(xs, wrist, dist_m)[0]))
    v0 = int(round(sc.project(xs, wrist, dist_m)[1]))
    v1 = int(round(sc.project(xs, wrist - 0.10 * H, dist_m)[1]))
    hand[v0 + 1:v1, u - 1:u + 2] = True
    sc._paint(hand, dist_m - 0.01, (200, 140, 110), PartLabel.LEFT_LOWER_ARM)
    gap = np.zeros_like(hand)
    gap[v0 + 1, :] = True
    gap &= sc.labels == PartLabel.LEFT_LOWER_ARM
    assert gap.any()
    sc.depth[gap] = 0.0  # no reading at the wrist
    hand &= ~gap
    frame = sc.frame(noise_m=0.002, seed=3)
    from dataclasses import replace
    on = replace(CFG, foreground=replace(CFG.foreground, grow_full_resolution=True))
    fg = extract_foreground(frame, config=on)
    assert fg.found, fg.reason
    assert fg.mask[hand].mean() > 0.9
    truth = sc.labels > 0
    assert (fg.mask & ~truth & (frame.depth_m > 0)).sum() < 0.02 * truth.sum()  # no wall, no floor
    # (without the growth the hand is lost: the test can fail)
    off = replace(CFG, foreground=replace(CFG.foreground, grow_full_resolution=False))
    assert extract_foreground(frame, config=off).mask[hand].mean() < 0.5


@pytest.mark.parametrize("dist_m", [1.2, 3.4])
def test_the_full_resolution_growth_takes_neither_floor_nor_wall(dist_m):
    from dataclasses import replace
    on = replace(CFG, foreground=replace(CFG.foreground, grow_full_resolution=True))
    frame, truth = person_frame(dist_m=dist_m, noise_m=0.002)
    fg = extract_foreground(frame, config=on)
    assert fg.found and fg.n_people == 1, fg.reason
    assert _iou(fg.mask, truth > 0) > 0.9
    assert (fg.mask & (truth == 0)).sum() < 0.03 * (truth > 0).sum()


def testnear_side_free_cuts_only_the_far_side_of_each_edge():
    """near_side_free = valid pixels none of whose valid 4-neighbours is nearer across a depth
    edge (the edge rule of _edge_free, formulated directly), and its same-surface pairs are the
    valid pairs with no edge."""
    from woz_console.perception.foreground import _edge_free
    from woz_console.perception.foreground_growth import near_side_free
    from woz_console.perception.kinect_noise import kinect_edge_threshold_m

    cfg = CFG.foreground
    for seed in range(5):
        z = _stepped_depth(seed)
        valid = (z > cfg.min_depth_m) & (z < cfg.max_depth_m)
        thr = kinect_edge_threshold_m(z.copy(), cfg).astype(np.float64)
        zz = z.astype(np.float64)
        want = valid.copy()
        pairs = []
        for axis in (1, 0):
            a = (slice(None), slice(1, None)) if axis == 1 else (slice(1, None), slice(None))
            b = (slice(None), slice(None, -1)) if axis == 1 else (slice(None, -1), slice(None))
            pair = valid[a] & valid[b]
            edge = (np.abs(zz[a] - zz[b]) > np.minimum(thr[a], thr[b])) & pair
            want[a] &= ~(edge & (zz[a] > zz[b]))
            want[b] &= ~(edge & (zz[b] > zz[a]))
            pairs.append(pair & ~edge)
        got, same = near_side_free(z, valid, cfg, with_same=True)
        assert got.dtype == bool and np.array_equal(got, want), seed
        assert all(np.array_equal(s[2], p) for s, p in zip(same, pairs)), seed
        # the near side keeps its border pixels: more survive than under the two-sided rule
        assert _edge_free(z, valid, cfg).sum() < got.sum() < valid.sum()
