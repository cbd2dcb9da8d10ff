"""The standalone baseline: a joints JSONL -> static poses [II-E rule on segment boxes] -> Table II levels."""

import json

import numpy as np
import pytest

from kinect_io.errors import InputError
from woz_console.perception.types import UNKNOWN, Foreground
from woz_console.skeleton import read_joints_jsonl, segment_boxes, static_poses_from_skeletons
from woz_console.skeleton.joints import Skeleton

# A person 2 m in front of a level camera, facing it (their left = +x, forward = -z), joint centres.
TRUNK = {"head": (0.0, -0.75, 2.0), "shoulder_center": (0.0, -0.5, 2.0), "shoulder_left": (0.18, -0.5, 2.0),
         "shoulder_right": (-0.18, -0.5, 2.0), "spine": (0.0, -0.2, 2.0), "hip_center": (0.0, 0.0, 2.0),
         "hip_left": (0.09, 0.0, 2.0), "hip_right": (-0.09, 0.0, 2.0)}
CROSSED = {"elbow_left": (0.2, -0.2, 1.92), "hand_left": (-0.12, -0.12, 1.84),
           "elbow_right": (-0.2, -0.2, 1.92), "hand_right": (0.12, -0.12, 1.84)}
BEHIND = {"elbow_left": (0.2, -0.25, 2.08), "hand_left": (0.05, -0.05, 2.18),
          "elbow_right": (-0.2, -0.25, 2.08), "hand_right": (-0.05, -0.05, 2.18)}


def _line(t, arms, jitter_m=0.0, rng=None):
    joints = {**TRUNK, **arms}
    if jitter_m:
        joints = {k: list(np.asarray(v) + rng.normal(0, jitter_m, 3)) for k, v in joints.items()}
    return json.dumps({"t_s": round(t, 3), "frame_index": int(round(t * 10)), "source": "test",
                       "joints": {k: list(v) for k, v in joints.items()}})


def test_static_poses_from_a_joints_file(tmp_path):
    rng = np.random.default_rng(0)
    lines = []
    for i in range(60):  # 0-5.9 s crossed arms (sway of a few mm)
        lines.append(_line(i * 0.1, CROSSED, 0.003, rng))
    for i in range(10):  # 6-6.9 s the arms move behind the back
        w = (i + 1) / 10
        arms = {k: tuple((1 - w) * np.asarray(CROSSED[k]) + w * np.asarray(BEHIND[k])) for k in CROSSED}
        lines.append(_line(6.0 + i * 0.1, arms))
    for i in range(50):  # 7-11.9 s hands behind the back
        lines.append(_line(7.0 + i * 0.1, BEHIND, 0.003, rng))
    path = tmp_path / "joints.jsonl"
    path.write_text("\n".join(lines) + "\n")
    poses = static_poses_from_skeletons(read_joints_jsonl(path))
    assert len(poses) == 2
    first, second = poses
    assert first.t_start == pytest.approx(0.0) and first.t_detected == pytest.approx(4.0, abs=0.11)
    assert 5.9 <= first.t_end <= 6.2
    assert (first.accessibility.level, first.accessibility.finer) == ("IV", 12)
    assert (first.features.arm_left.value, first.features.arm_right.value) == ("T", "T")
    assert (second.accessibility.level, second.accessibility.finer) == ("IV", 10)
    assert second.t_end == pytest.approx(11.9)


def test_untracked_trunk_breaks_no_pose_but_gives_unknown(tmp_path):
    # Shoulders untracked throughout: no upper-trunk box -> "no person" for the II-E rule -> no pose.
    sk = [Skeleton(i * 0.1, i, {k: np.array(v) for k, v in {**TRUNK, **CROSSED}.items()
                                if k not in ("shoulder_left", "shoulder_right")}) for i in range(60)]
    assert static_poses_from_skeletons(sk) == []
    boxes = segment_boxes(sk[0])
    assert boxes["upper_trunk"] is None and boxes["head"] is not None


def test_broken_joints_file_is_one_clear_error(tmp_path):
    path = tmp_path / "joints.jsonl"
    path.write_text(_line(0.0, CROSSED) + "\n" + '{"t_s": 0.1, "joints": {"hand_left": [1, 2]}}\n')
    with pytest.raises(InputError, match=r"joints.jsonl:2: joint 'hand_left' must be 3 finite numbers"):
        static_poses_from_skeletons(read_joints_jsonl(path))


def test_baseline_without_a_person_is_unknown_not_an_exception():
    pytest.importorskip("ai_edge_litert", reason="optional extra 'skeleton' not installed")
    from woz_console.skeleton import SkeletonBaseline, model_path

    if not model_path().is_file():
        pytest.skip("BlazePose model not fetched: python scripts/fetch_blazepose.py")
    from kinect_io.frames import RGBDFrame

    frame = RGBDFrame(np.zeros((480, 640, 3), np.uint8), np.zeros((480, 640), np.float32), 0.0, 0)
    res = SkeletonBaseline().process(frame, Foreground(np.zeros((480, 640), bool), False, "nobody in range"))
    assert res.accessibility.level == UNKNOWN and "nobody in range" in res.accessibility.reason
