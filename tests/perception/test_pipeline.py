"""The composed pipeline on labelled frames: static poses found, timed, fitted and classified."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from person_render import frame, person  # noqa: E402

from kinect_io.errors import InputError
from woz_console.perception.pipeline import Pipeline, PipelineConfig, PipelineSettings, parts_from_labels

ORACLE = PipelineConfig(pipeline=PipelineSettings(segmentation="oracle"))


def _sequence(poses, fps=10.0, seed=0):
    """poses: [(parts, seconds)]; the same rendered frame is reused with fresh noise per frame."""
    rng = np.random.default_rng(seed)
    t, i = 0.0, 0
    for parts, seconds in poses:
        base = frame(parts, t_s=0.0, index=0)
        for _ in range(int(round(seconds * fps))):
            noise = rng.normal(0, 0.0015, base.depth_m.shape) * base.depth_m ** 2
            depth = np.where(base.depth_m > 0, base.depth_m + noise, 0).astype(np.float32)
            yield type(base)(base.rgb, depth, t, i, base.intrinsics, base.ground_truth)
            t += 1.0 / fps
            i += 1


def test_parts_from_labels_boxes():
    labels = np.zeros((480, 640), np.uint8)
    labels[10:20, 30:50] = 1
    parts = parts_from_labels(labels)
    assert parts.boxes["head"].to_list() == [30, 10, 50, 20]
    assert parts.boxes["upper_trunk"] is None


def test_two_static_poses_oracle_segmentation():
    pipe = Pipeline(ORACLE)
    poses, results = [], []
    for f in _sequence([(person(2.0, 0.0, "crossed_front"), 5.0), (person(2.0, 25.0, "at_sides"), 5.0)]):
        r = pipe.process(f)
        results.append(r)
        if r.new_static_pose:
            poses.append(r.new_static_pose)
        if r.ended_static_pose:
            poses[-1] = r.ended_static_pose
    last = pipe.finish()
    assert last is not None
    poses[-1] = last
    assert len(poses) == 2
    first, second = poses
    assert first.t_start == 0.0 and first.t_detected == pytest.approx(4.0) and first.t_end == pytest.approx(5.0)
    f = first.features
    assert (f.upper_trunk.value, f.lower_trunk.value, f.lean.value) == ("T", "T", "upright")
    assert (f.arm_left.value, f.arm_right.value, f.arms.value) == ("T", "T", "T")
    assert (first.accessibility.level, first.accessibility.finer) == ("IV", 12)
    s = second.features
    assert (s.upper_trunk.value, s.lower_trunk.value) == ("A", "A")
    assert abs(s.upper_trunk.measure_deg) == pytest.approx(25.0, abs=4.0)
    assert s.arms.value == "N" and (second.accessibility.level, second.accessibility.finer) == ("I", 2)
    assert second.t_end == pytest.approx(9.9)
    line = first.to_json_dict()
    assert set(line["ellipsoids"]) == {"head", "upper_trunk", "lower_trunk", "left_upper_arm",
                                       "right_upper_arm", "left_lower_arm", "right_lower_arm"}
    r = results[45]
    assert r.static_pose is not None and 0 < len(r.points_cam_m) <= 5000 and len(r.points_part) == len(r.points_cam_m)
    assert "segment_ms" in r.timings_ms and r.status.startswith("static pose")


def test_reinitialise_request_forgets_the_pose():
    pipe = Pipeline(ORACLE)
    frames = list(_sequence([(person(2.0), 5.0)]))
    for f in frames[:45]:
        r = pipe.process(f)
    assert r.static_pose is not None
    pipe.request_reinitialise()
    r = pipe.process(frames[45])
    assert r.static_pose is None and r.held_s == 0.0
    assert r.ended_static_pose is not None and r.ended_static_pose.t_end == frames[45].t_s


def test_oracle_without_ground_truth_says_so():
    f = next(_sequence([(person(2.0), 0.1)]))
    bare = type(f)(f.rgb, f.depth_m, f.t_s, f.index, f.intrinsics, None)
    r = Pipeline(ORACLE).process(bare)
    assert r.parts is None and "ground truth" in r.status


def test_config_from_toml(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[static_pose]\nhold_s = 3\n[classification]\ntoward_max_deg = 2.5\n[pipeline]\nsegmentation = \"oracle\"\n")
    c = PipelineConfig.from_toml(p)
    assert c.static_pose.hold_s == 3.0 and c.classification.toward_max_deg == 2.5 and c.pipeline.segmentation == "oracle"
    p.write_text("[static_pose]\nhold_seconds = 3\n")
    with pytest.raises(InputError, match="hold_seconds"):
        PipelineConfig.from_toml(p)


def test_real_pcl_frame_reports_no_single_person():
    # ../shared/data/real/pcl_five_people: people walking away; the pipeline must not crash and
    # must say that no single person faces the robot (issue 3, "Real-frame check").
    from kinect_io.source import open_source

    path = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real" / "pcl_five_people"
    if not path.is_dir():
        pytest.skip(f"{path} not present")
    with open_source(f"tum:{path}", realtime=False) as source:
        results = [Pipeline().process(f) for f in source]
    assert results and all(r.static_pose is None for r in results)
    assert "no single person" in results[0].status


def test_oracle_pipeline_on_synthetic_frames():
    # The synthetic scene's first person: the start pose (a 6 s hold), a transition, a pose.
    synthetic = pytest.importorskip("kinect_io.synthetic", reason="synthetic scene not in this build")
    ev = synthetic.evaluation_scenarios(seed=3, n_poses=1, per_person=1)
    source = ev.open()
    first = ev.holds[0]
    pipe = Pipeline(ORACLE)
    poses = []
    end_index = int((ev.holds[1].t_end_s if len(ev.holds) > 1 else first.t_end_s) * source.nominal_fps)
    for i in range(0, end_index, 3):  # 10 fps is plenty for the timing and keeps the test fast
        frame = source.read_frame(i)
        r = pipe.process(frame)
        if r.new_static_pose is not None:
            poses.append((r.new_static_pose, frame.ground_truth.held, frame.ground_truth.hold_id))
    assert poses, "no static pose found"
    assert all(held for _, held, _ in poses), "a static pose was reported during a transition"
    pose, _, hold_id = poses[0]
    assert hold_id == first.hold_id
    assert pose.t_start <= first.t_start_s + 0.5 and pose.t_detected >= pose.t_start + 4.0
    assert (pose.accessibility.level, pose.accessibility.finer) == (first.level, first.finer)


def test_start_pose_held_5_s_is_a_static_pose_from_its_start():
    # The static-pose clock runs while the start pose is still being confirmed (II-C/II-E), so a
    # start pose held a little over 4 s is a static pose whose hold began at the first frame.
    from kinect_io import open_source

    pipeline = Pipeline(PipelineConfig())
    poses, phases = [], []
    with open_source("synthetic:init?seed=0&duration_s=5", realtime=False) as src:
        for f in src:
            result = pipeline.process(f)
            phases.append(result.init_state)
            if result.new_static_pose is not None:
                poses.append(result.new_static_pose)
    assert "holding" in phases and phases[-1] == "done"
    assert len(poses) == 1
    assert poses[0].t_start < 0.5 and 4.0 <= poses[0].t_detected < 4.6
    assert poses[0].accessibility.known


def test_static_pose_combines_fits_of_the_holds_earlier_frames(monkeypatch):
    # PipelineSettings.pose_fits: the hold's frames at held 1, 2, 3 s are fitted too and the
    # pose is classified from all four fits (nisa_features.combine_fits); pose_fits = 1: one fit.
    import woz_console.perception.pipeline as pl

    seen = []
    real = pl.combine_fits
    monkeypatch.setattr(pl, "combine_fits", lambda fits, **kw: (seen.append(len(fits)), real(fits, **kw))[1])
    for n in (4, 1):
        cfg = PipelineConfig(pipeline=PipelineSettings(segmentation="oracle", pose_fits=n))
        pipe = Pipeline(cfg)
        fitted_at = []
        for f in _sequence([(person(2.0, 0.0, "at_sides"), 4.5)], fps=5.0):
            r = pipe.process(f)
            if "fit_classify_ms" in r.timings_ms:
                fitted_at.append(round(r.held_s, 1))
        assert seen[-1] == n
        assert fitted_at == ([1.0, 2.0, 3.0, 4.0] if n == 4 else [4.0])
        assert pipe.current_static_pose.accessibility.level == "IV"
    with pytest.raises(InputError, match="pose_fits"):
        PipelineConfig.from_dict({"pipeline": {"pose_fits": 0}})


def test_arm_memory_keeps_where_each_lower_arm_was_seen():
    # _remember_arms: each visible lower arm's depth relative to the upper trunk, with a sample of
    # its points (nisa_features.sighted_arm_class measures an arm hidden later in the hold from them)
    f = frame(person(), t_s=1.0, index=0)
    pipe = Pipeline(ORACLE)
    parts = parts_from_labels(f.ground_truth.labels)
    pipe._remember_arms(f, parts)
    from kinect_io.body import PartLabel
    for side, label in (("left", PartLabel.LEFT_LOWER_ARM), ("right", PartLabel.RIGHT_LOWER_ARM)):
        (seen,) = getattr(pipe._arm_memory, side)
        assert seen.t_s == 1.0 and 10 <= len(seen.points_cam_m) <= 48
        pts = np.asarray(seen.points_cam_m)
        mask = f.ground_truth.labels == label
        vs, us = np.nonzero(mask)
        own = f.intrinsics.backproject(us, vs, f.depth_m[vs, us])
        # every kept point is one of that arm's own points
        assert np.min(np.linalg.norm(own[None, :, :] - pts[:, None, :], axis=2), axis=1).max() < 1e-6
    hidden = f.ground_truth.labels.copy()
    hidden[hidden == PartLabel.RIGHT_LOWER_ARM] = PartLabel.UPPER_TRUNK
    pipe._remember_arms(type(f)(f.rgb, f.depth_m, 2.0, 1, f.intrinsics, f.ground_truth), parts_from_labels(hidden))
    assert len(pipe._arm_memory.right) == 1 and len(pipe._arm_memory.left) == 2  # not visible: kept as it was


def test_arm_memory_box_search_is_the_whole_frame_search():
    # _remember_arms searches each part inside its box (BodyParts.boxes); the same sighting as a
    # search of the whole frame: odd and even box edges, holes without depth, a BodyParts
    # without boxes (whole frame searched), a part whose box is None (no pixels)
    from kinect_io.body import PartLabel
    from woz_console.perception.types import BodyParts

    f = frame(person(), t_s=1.0, index=0)
    rng = np.random.default_rng(3)
    depth = np.where(rng.random(f.depth_m.shape) < 0.1, 0.0, f.depth_m).astype(np.float32)
    g = type(f)(f.rgb, depth, 1.0, 0, f.intrinsics, f.ground_truth)
    labels = f.ground_truth.labels.copy()
    for shift in (0, 1):
        lab = np.roll(labels, shift, axis=(0, 1))
        runs = []
        for parts in (parts_from_labels(lab), BodyParts(lab, {})):
            pipe = Pipeline(ORACLE)
            pipe._remember_arms(g, parts)
            runs.append(pipe._arm_memory)
        for side in ("left", "right"):
            (a,), (b,) = getattr(runs[0], side), getattr(runs[1], side)
            assert a.rel_depth_m == b.rel_depth_m
            np.testing.assert_array_equal(a.points_cam_m, b.points_cam_m)
    pipe = Pipeline(ORACLE)
    none_box = dict(parts_from_labels(labels).boxes, left_lower_arm=None)
    pipe._remember_arms(g, BodyParts(labels, none_box))
    assert pipe._arm_memory.left == () and len(pipe._arm_memory.right) == 1
    # the median the memory takes (partial_sort.np_median) is numpy's, odd and even sizes
    from woz_console.perception.partial_sort import np_median
    for n in (1, 2, 7, 48, 1001):
        v = rng.random(n).astype(np.float32)
        assert float(np_median(v)) == float(np.median(v))
    z = depth[labels == PartLabel.UPPER_TRUNK]
    assert float(np_median(z[z > 0])) == float(np.median(z[z > 0]))
