"""The synthetic scene: spec parsing, ground-truth consistency, determinism, arm configurations."""

from __future__ import annotations

import numpy as np
import pytest

from kinect_io.body import MODEL_PARTS, PART_LABELS, PartLabel
from kinect_io.errors import SourceError
from kinect_io.source import open_source
from kinect_io.synthetic import (ARM_CONFIGS, EXPECTED_ARMS, N_SKIN_TONES, evaluation_scenarios,
                                 in_chai_ngan, open_synthetic, parse_spec)
from kinect_io.synthetic.kinematics import Placement, Pose, build_body
from kinect_io.synthetic.scenarios import arms_plausible, sample_person
from kinect_io.synthetic.truth import nisa_truth
from woz_console.perception.table_ii import classify


# --- spec parsing ------------------------------------------------------------------------------

@pytest.mark.parametrize("arg, name, params", [
    (None, "study", {}), ("", "study", {}), ("study", "study", {}),
    ("study?seed=3", "study", {"seed": 3}),
    ("hold_crossed_front?distance_m=2.5&seed=1", "hold_crossed_front", {"distance_m": 2.5, "seed": 1}),
    ("eval?seed=2&poses=7", "eval", {"seed": 2, "poses": 7}),
])
def test_spec_parses(arg, name, params):
    assert parse_spec(arg) == (name, params)


@pytest.mark.parametrize("arg, words", [
    ("nope", ["unknown scenario", "'nope'", "study", "hold_crossed_front"]),
    ("study?colour=red", ["unknown key", "'colour'", "seed", "distance_m"]),
    ("study?seed=abc", ["seed", "not a int"]),
    ("init?distance_m=9", ["distance_m", "outside"]),
    ("init?poses=3", ["poses", "only applies"]),
])
def test_spec_errors_name_the_problem(arg, words):
    with pytest.raises(SourceError) as err:
        parse_spec(arg)
    msg = str(err.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg


def test_open_source_dispatches_and_errors():
    with pytest.raises(SourceError, match="unknown scenario 'walk_out'"):
        open_source("synthetic:walk_out")
    src = open_source("synthetic:empty_room?duration_s=0.1", realtime=False)
    assert src.kind == "synthetic" and src.is_live and src.nominal_fps == 30
    frames = list(src)
    assert len(frames) == len(src) == 3
    assert [f.index for f in frames] == [0, 1, 2]
    assert np.allclose([f.t_s for f in frames], [0, 1 / 30, 2 / 30])
    gt = frames[0].ground_truth
    assert not gt.labels.any() and len(gt.ellipsoids) == 0 and not gt.held
    with pytest.raises(TypeError):
        len(open_synthetic("study", realtime=False))  # the study loops forever


# --- determinism -------------------------------------------------------------------------------

def test_same_seed_same_frames_different_seed_differs():
    a = open_synthetic("walk_in?seed=4", realtime=False)
    b = open_synthetic("walk_in?seed=4", realtime=False)
    c = open_synthetic("walk_in?seed=5", realtime=False)
    for i in (60, 100, 20):  # walking, a transition, empty room (random access, any order)
        fa, fb, fc = a.read_frame(i), b.read_frame(i), c.read_frame(i)
        assert np.array_equal(fa.rgb, fb.rgb) and np.array_equal(fa.depth_m, fb.depth_m)
        assert np.array_equal(fa.ground_truth.labels, fb.ground_truth.labels)
        assert not np.array_equal(fa.rgb, fc.rgb)
    # re-rendering a frame after others (caches warm) gives the same arrays
    assert np.array_equal(a.read_frame(60).depth_m, b.read_frame(60).depth_m)
    # and consecutive frames differ (sensor noise is per frame)
    assert not np.array_equal(a.read_frame(61).depth_m, a.read_frame(62).depth_m)


def test_misregistration_shifts_colour_against_depth_and_labels():
    # misreg_px=2: the colour image moves 2 px right and down; depth and labels do not.
    a = open_synthetic("init?seed=3", realtime=False).read_frame(10)
    b = open_synthetic("init?seed=3&misreg_px=2", realtime=False).read_frame(10)
    assert np.array_equal(a.depth_m, b.depth_m)
    assert np.array_equal(a.ground_truth.labels, b.ground_truth.labels)
    assert np.array_equal(a.rgb[10:-10, 10:-10], b.rgb[12:-8, 12:-8])
    assert not np.array_equal(a.rgb, b.rgb)


# --- ground truth consistency ------------------------------------------------------------------

def _frame(spec, i=30):
    src = open_synthetic(spec, realtime=False)
    return src, src.read_frame(i)


@pytest.mark.parametrize("spec", ["hold_crossed_front?seed=2&distance_m=1.6",
                                  "hold_hand_on_head_other_behind?seed=3&distance_m=3.0"])
def test_labels_agree_with_depth_and_ellipsoids(spec):
    src, f = _frame(spec)
    gt = f.ground_truth
    true_z = src.renderer.true_depth(f.index)
    lab = gt.labels
    person = lab > 0
    assert person.sum() > 3000
    # labelled pixels are exactly the person's visible surface (nearer than the room)
    assert np.all(np.isfinite(true_z[person]))
    assert np.all(true_z[person] < src.renderer.bg_z[person])
    # the sensor depth on labelled pixels sits on the true surface (noise + quantisation)
    valid = person & (f.depth_m > 0)
    assert valid.sum() > 0.75 * person.sum()
    err = np.abs(f.depth_m[valid] - true_z[valid])
    assert np.median(err) < 0.02 and np.mean(err < 0.06) > 0.97
    # each part's pixels back-project inside that part's true ellipsoid (inflated a little)
    v, u = np.nonzero(valid)
    P = f.intrinsics.backproject(u, v, f.depth_m[v, u])
    n_in = n_all = 0
    for name in MODEL_PARTS:
        sel = lab[v, u] == PART_LABELS[name]
        if sel.sum() < 30:
            continue
        e = gt.ellipsoids[name]
        q = (P[sel] - e.center_m) @ e.R / e.radii_m
        inside = np.sum(q ** 2, axis=1) <= 1.5 ** 2  # sensor noise is ~2 cm at 3 m
        # a bent forearm + hand is not an ellipsoid: its tips may stick out a little
        assert inside.mean() > 0.75, (name, inside.mean())
        n_in, n_all = n_in + inside.sum(), n_all + inside.size
    assert n_in / n_all > 0.95


def test_label_counts_and_left_right():
    _, f = _frame("init?seed=1&distance_m=2.0")
    lab = f.ground_truth.labels
    counts = {name: int((lab == PART_LABELS[name]).sum()) for name in PART_LABELS}
    for name, n in counts.items():
        assert n > 150, (name, n)
    # areas in plausible proportion: trunk > head > a lower arm; legs the largest
    assert counts["upper_trunk"] > counts["head"] > 0.5 * counts["left_lower_arm"]
    assert counts["lower_body"] > counts["upper_trunk"]
    # the person's left arm is on the image's right when they face the camera
    ul = np.nonzero(lab == PartLabel.LEFT_LOWER_ARM)[1].mean()
    ur = np.nonzero(lab == PartLabel.RIGHT_LOWER_ARM)[1].mean()
    assert ul > ur


@pytest.mark.parametrize("tone", range(N_SKIN_TONES))
def test_skin_inside_chai_ngan_clothes_mostly_outside(tone):
    _, f = _frame(f"hold_at_sides?seed=10&skin={tone}")
    lab, rgb = f.ground_truth.labels, f.rgb
    assert f.ground_truth.extra["skin_tone_index"] == tone
    lower_arm = (lab == PartLabel.LEFT_LOWER_ARM) | (lab == PartLabel.RIGHT_LOWER_ARM)
    assert in_chai_ngan(rgb[lower_arm]).mean() > 0.8
    head = lab == PartLabel.HEAD
    assert in_chai_ngan(rgb[head]).mean() > 0.5  # face + neck; hair is not skin


def test_shirts_mostly_outside_skin_map():
    fractions = []
    for seed in range(6):
        _, f = _frame(f"hold_at_sides?seed={seed}", 0)
        lab = f.ground_truth.labels
        fractions.append(in_chai_ngan(f.rgb[lab == PartLabel.UPPER_TRUNK]).mean())
    fractions = np.array(fractions)
    assert np.mean(fractions < 0.2) >= 0.6, fractions


# --- arm configurations and NISA truth ---------------------------------------------------------

@pytest.mark.parametrize("config", ARM_CONFIGS)
def test_every_arm_config_renders_with_its_arm_classes(config):
    src, f = _frame(f"hold_{config}?seed=7", 3)
    gt = f.ground_truth
    assert gt.arm_config == config and gt.held and gt.hold_id == 0
    assert (gt.arm_left, gt.arm_right) == EXPECTED_ARMS[config]
    level, finer, arms = classify(gt.upper_trunk, gt.lower_trunk, gt.lean, gt.arm_left, gt.arm_right)
    assert (gt.level, gt.finer, gt.arms) == (str(level), finer, str(arms))
    assert gt.upper_trunk == gt.lower_trunk == "T"
    assert gt.lean == ("forward" if config == "hands_behind_leaning_forward" else "upright")
    assert (gt.labels > 0).sum() > 2000
    assert set(gt.ellipsoids) == set(MODEL_PARTS)


@pytest.mark.parametrize("stature, girth", [(1.50, 0.88), (1.95, 1.22), (1.72, 1.0)])
def test_arm_configs_hold_across_body_sizes_and_mirroring(stature, girth):
    from dataclasses import replace
    person = sample_person(3, stature_m=stature)
    person = replace(person, shape=replace(person.shape, girth=girth))
    for config in ARM_CONFIGS:
        for mirror in (False, True):
            lean = 15.0 if config == "hands_behind_leaning_forward" else 0.0
            pose = Pose(0.5, 0.5, lean, 0.0, config, mirror)
            assert arms_plausible(person, pose), (config, mirror)
            body = build_body(person, pose, Placement(0.2, 2.2))
            t = nisa_truth(body, np.array([0.0, 0.0, 1.2]), person.shape.chest_half_depth_m)
            want = EXPECTED_ARMS[config][::-1] if mirror else EXPECTED_ARMS[config]
            assert (t.arm_left, t.arm_right) == want, (config, mirror)
            assert min(t.margins["arm_left_m"], t.margins["arm_right_m"]) > 0.02, (config, t.margins)


def test_trunk_and_lean_truth_follow_the_definitions():
    person = sample_person(0)
    cam = np.array([0.0, 0.0, 1.2])
    cases = [
        (Pose(1.0, 9.0), ("T", "N", "upright")),
        (Pose(30.0, 9.0), ("A", "N", "upright")),
        (Pose(-30.0, -35.0, 15.0), ("A", "A", "forward")),
        (Pose(0.5, 0.5, -12.0), ("T", "T", "back")),
        (Pose(9.0, 0.5, 0.0, 12.0), ("N", "T", "left")),
        (Pose(0.5, 0.5, 0.0, -12.0), ("T", "T", "right")),
    ]
    for pose, (up, lo, lean) in cases:
        for x in (-0.5, 0.0, 0.6):  # off the optical axis too: yaw is w.r.t. the line of sight
            t = nisa_truth(build_body(person, pose, Placement(x, 1.2)), cam, person.shape.chest_half_depth_m)
            assert (t.upper_trunk, t.lower_trunk, t.lean) == (up, lo, lean), (pose, x, t)
            # yaw is the horizontal projection: a forward lean widens it slightly (tan/cos)
            assert abs(abs(t.upper_trunk_yaw_deg) - abs(pose.upper_yaw_deg)) < 1.2
    # signed yaw: turning to the person's left is positive
    t = nisa_truth(build_body(person, Pose(30.0, 30.0), Placement(0.0, 2.0)), cam, 0.12)
    assert t.upper_trunk_yaw_deg > 25 and t.lower_trunk_yaw_deg > 25


def test_evaluation_set_covers_configs_tones_distances():
    ev = evaluation_scenarios(seed=1, n_poses=20, per_person=4)
    assert ev.spec.startswith("eval?seed=1")
    poses = [h for h in ev.holds if h.pose_name != "init"]
    assert len(poses) == 20
    assert {h.arm_config for h in poses} == set(ARM_CONFIGS)
    assert len({h.skin_tone_index for h in ev.holds}) == 5  # 5 people, distinct tones
    dist = np.array([h.distance_m for h in poses])
    assert dist.min() < 1.6 and dist.max() > 3.0 and dist.max() <= 3.6
    for h in ev.holds:
        assert h.t_end_s - h.t_start_s >= 5.0
        m = h.margins
        assert m["upper_trunk_deg"] >= 1.0 and m["lower_trunk_deg"] >= 1.0, h
        assert m["lean_deg"] >= 2.0, h
        assert (h.arm_left, h.arm_right) == (EXPECTED_ARMS[h.arm_config] if h.pose_name != "init"
                                             else ("N", "N")) or h.arm_config in (
            "hand_on_head_other_behind", "reach_toward_robot", "hand_to_chin_on_other_arm",
            "grasp_other_elbow", "crossed_front")  # asymmetric configs may be mirrored
    # the source renders the same holds: a frame inside hold k carries hold_id k and its classes
    src = ev.open()
    h = poses[3]
    f = src.read_frame(int((h.t_start_s + 1.0) * 30))
    gt = f.ground_truth
    assert gt.held and gt.hold_id == h.hold_id and gt.level == h.level and gt.finer == h.finer


def test_intrinsics_override_renders_at_that_camera():
    from kinect_io.frames import CameraIntrinsics
    small = CameraIntrinsics(fx=262.5, fy=262.5, cx=159.5, cy=119.5, width=320, height=240)
    src = open_source("synthetic:hold_crossed_front?seed=7", realtime=False, intrinsics=small)
    assert src.intrinsics == small
    f = src.read_frame(0)
    full = open_synthetic("hold_crossed_front?seed=7", realtime=False).read_frame(0)
    assert f.rgb.shape == (240, 320, 3) and f.intrinsics == small
    # half the focal length and size: about a quarter of the labelled pixels, same truth
    ratio = (f.ground_truth.labels > 0).sum() / (full.ground_truth.labels > 0).sum()
    assert 0.2 < ratio < 0.3
    assert f.ground_truth.finer == full.ground_truth.finer


def test_mirror_key_swaps_the_active_arm():
    gt = open_synthetic("hold_reach_toward_robot?seed=7&mirror=1", realtime=False).read_frame(0).ground_truth
    assert (gt.arm_left, gt.arm_right) == ("T", "N")
    with pytest.raises(SourceError, match="only applies"):
        parse_spec("study?mirror=1")
