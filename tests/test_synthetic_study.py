"""The synthetic study session and short scenarios: hold timing, held flag, sway, people coming and going."""

from __future__ import annotations

import numpy as np
import pytest

from kinect_io.body import MODEL_PARTS, PART_LABELS
from kinect_io.synthetic import open_synthetic


@pytest.fixture(scope="module")
def study():
    return open_synthetic("study?seed=2", realtime=False)


def test_study_timeline_holds_and_transitions(study):
    segs = study.scenario.actors[0].segments
    holds = [s for s in segs if s.kind == "hold"]
    moves = [s for s in segs if s.kind == "move"]
    assert holds[0].name == "init" and holds[0].pose_a.arm_config == "at_sides"
    assert holds[0].pose_a.upper_yaw_deg == holds[0].pose_a.lower_yaw_deg == 0.0
    assert holds[0].t1_s - holds[0].t0_s >= 5.0
    assert len(holds) >= 10
    assert all(h.t1_s - h.t0_s >= 5.0 for h in holds)
    assert all(1.0 <= m.t1_s - m.t0_s <= 2.0 for m in moves)
    # segments tile the cycle with no gap; holds alternate with transitions
    assert all(abs(a.t1_s - b.t0_s) < 1e-9 for a, b in zip(segs, segs[1:]))
    assert [s.kind for s in segs[:5]] == ["hold", "move", "hold", "move", "hold"]
    assert len({h.pose_a.arm_config for h in holds}) >= 5  # varied
    assert study.endless


def test_held_flag_and_hold_ids_follow_the_timeline(study):
    segs = study.scenario.actors[0].segments
    for seg in segs[:6]:
        mid = int((seg.t0_s + seg.t1_s) / 2 * 30)
        gt = study.read_frame(mid).ground_truth
        assert gt.held == (seg.kind == "hold")
        assert gt.hold_id == seg.hold_id
    # the study loops: the next cycle repeats the poses with new hold ids
    cycle = study.scenario.duration_s
    n = study.scenario.n_holds_per_cycle()
    gt = study.read_frame(int((cycle + (segs[0].t0_s + segs[0].t1_s) / 2) * 30)).ground_truth
    assert gt.held and gt.hold_id == n and gt.pose_name == "init"


def _boxes(labels):
    H, W = labels.shape
    out = {}
    for name in MODEL_PARTS:
        v, u = np.nonzero(labels == PART_LABELS[name])
        if v.size > 30:
            # robust extent (0.5-99.5 %): a one-pixel sliver where two parts' surfaces meet at
            # a silhouette may come and go with the sway
            (u0, u1), (v0, v1) = np.percentile(u, [0.5, 99.5]), np.percentile(v, [0.5, 99.5])
            out[name] = np.array([u.mean() / W, v.mean() / H, (u1 - u0) / W, (v1 - v0) / H])
    return out


def test_sway_stays_well_inside_the_static_pose_tolerance():
    # the nearest distance makes sway largest in the image
    src = open_synthetic("hold_crossed_front?seed=1&distance_m=1.0&duration_s=6", realtime=False)
    boxes = [_boxes(src.read_frame(i).ground_truth.labels) for i in range(0, 180, 12)]
    ref = boxes[0]
    worst = max(np.abs(b[k] - ref[k]).max() for b in boxes for k in ref if k in b)
    assert worst < 0.0125  # half of the paper's 2.5 % (II-E)
    moved = max(np.abs(b[k] - ref[k]).max() for b in boxes for k in ref if k in b)
    assert moved > 0  # it does sway


def test_walk_in_two_people_and_empty_room():
    src = open_synthetic("walk_in?seed=3", realtime=False)
    f0 = src.read_frame(10)
    assert not f0.ground_truth.labels.any() and f0.ground_truth.pose_name == "empty"
    walking = src.read_frame(int(3.0 * 30)).ground_truth
    assert walking.labels.any() and not walking.held
    seg = [s for s in src.scenario.actors[0].segments if s.name == "init"][0]
    init = src.read_frame(int((seg.t0_s + 2) * 30)).ground_truth
    assert init.held and init.upper_trunk == init.lower_trunk == "T" and init.level == "IV"
    two = open_synthetic("two_people?seed=1", realtime=False).read_frame(60)
    assert two.ground_truth.extra["n_people"] == 2
    # the passer-by is rendered (depth changes) but not labelled as the subject
    assert two.ground_truth.labels.any()
