"""A recording read back with rerun's own reader: entities, counts, timelines, events, poses, JSONL, replay."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import recording_fakes as F  # noqa: E402

from kinect_io.errors import InputError  # noqa: E402
from kinect_io.frames import CameraIntrinsics  # noqa: E402
from kinect_io.source import open_source  # noqa: E402
from woz_console.events import StaticPoseDetected, stamp  # noqa: E402
from woz_console.recording import entities as E  # noqa: E402
from woz_console.recording import session_path  # noqa: E402
from woz_console.recording.eventlog import events_path_for, read_event_log  # noqa: E402
from woz_console.recording.reader import read_recording  # noqa: E402
from woz_console.recording.recorder import SessionRecorder, rotation_to_xyzw  # noqa: E402
from woz_console.recording.rrd_source import RrdSource  # noqa: E402

POSE_CHECKS = {15, 30, 60, 75, 105, 120}  # frames where a pose was detected or ended


@pytest.fixture(scope="module")
def session(fake_session):
    path, recorder, logged = fake_session
    return path, recorder, logged, read_recording(path)


def test_entities_and_counts(session):
    path, recorder, _, rec = session
    rows = rec.entity_rows
    assert rows[E.RGB] == F.N_FRAMES and rec.frame_indices == tuple(range(F.N_FRAMES))
    expected_depth = set(range(0, F.N_FRAMES, recorder.config.depth_every_n)) | POSE_CHECKS
    assert set(rec.depth_indices) == expected_depth
    assert rows[E.PART_BOXES] == F.N_FRAMES and rows[E.HELD] == F.N_FRAMES
    assert rows[E.PART_LABELS] == len(set(range(0, F.N_FRAMES, recorder.config.labels_every_n)) | POSE_CHECKS)
    assert rows[E.POINTS] == len(set(range(0, F.N_FRAMES, recorder.config.points_every_n)) | POSE_CHECKS)
    assert rows[E.ELLIPSOIDS] == 3 + 3  # 3 poses logged + 3 cleared at their end
    assert rows[E.CAMERA] == 1 and rows[E.SESSION] == 1
    # level/finer only while a pose is held: frames 15-29, 60-74, 105-119
    assert rows[E.LEVEL] == 45 + 1 and rows[E.FINER] == 45 + 1  # + the static SeriesPoints style row
    assert rows[E.STAGE_INDEX] == 4 * 2 + 1  # 4 stage events, each a step (old, new) + static style
    assert rows[E.TIMINGS] == F.N_FRAMES + 1  # all steps in one entity + static series names
    assert {"frame", "source_time", "wall_time"} <= rec.timelines
    assert rec.frame_times_s[30] == pytest.approx(1.0)
    assert recorder.frames_dropped == 0 and rec.summary["frames_logged"] == F.N_FRAMES
    assert rec.clean_close


def test_session_metadata_is_static_and_complete(session):
    _, _, _, rec = session
    s = rec.session
    assert s["meta_version"] == E.RECORDING_FORMAT_VERSION
    assert (s["participant_id"], s["condition"], s["operator"], s["software_version"]) == ("P01", "A", "op", "0.1.0")
    assert s["stage_script_hashes"] == {"introduction": "abc"} and s["config"] == {"k": 1}
    assert rec.intrinsics == F.INTR


def test_every_event_in_rrd_and_jsonl_identical(session):
    path, _, logged, rec = session
    want = [r.to_dict() for r in logged]
    operator_rrd = [r.to_dict() for r in rec.events if r.actor == "operator" or r.event.kind == "session.stopped"]
    assert operator_rrd == want
    jsonl = list(read_event_log(events_path_for(path)))
    assert events_path_for(path).name == "events.jsonl"
    assert [r.to_dict() for r in jsonl] == [r.to_dict() for r in rec.events]
    kinds = [r.event.kind for r in rec.events]
    assert kinds[0] == "session.started" and kinds[-1] == "session.stopped"
    assert kinds.count("pose.static") == 3 and kinds.count("pose.ended") == 3


def test_static_poses_with_stage_end_and_features(session):
    _, _, _, rec = session
    poses = rec.poses()
    assert [p.pose_id for p in poses] == [0, 1, 2]
    assert [p.stage for p in poses] == ["introduction", "instruction", "instruction"]
    assert [(p.level, p.finer) for p in poses] == F.LEVELS[:3]
    assert [p.t_end for p in poses] == pytest.approx([1.0, 2.5, 4.0])
    p0 = poses[0].pose
    assert p0["t_start"] == pytest.approx(0.0) and p0["t_detected"] == pytest.approx(0.5)
    assert set(p0["ellipsoids"]) == set(F.MODEL_PARTS) and p0["ellipsoids"]["right_lower_arm"]["estimated"]
    assert p0["features"]["lean"]["value"] == "upright"
    assert [(s.stage_id, s.t_start_s) for s in rec.stages()] == [("introduction", pytest.approx(2 / 30)),
                                                                 ("instruction", pytest.approx(50 / 30))]


def test_pose_events_are_not_duplicated_when_the_console_also_publishes_them(tmp_path):
    rec = SessionRecorder(tmp_path / "d.rrd", meta=F.meta(), intrinsics=F.INTR)
    pipe = F.FakePipeline(**F.POSE_FRAMES)
    for i in range(20):
        frame = F.make_frame(i)
        result = pipe.process(frame)
        rec.log_frame(frame, result)
        if result.new_static_pose is not None:  # the console's bus echo of the same pose
            rec.log_event(stamp(StaticPoseDetected(pose=result.new_static_pose.to_json_dict()),
                                t_source_s=frame.t_s, seq=99, actor="pipeline"))
    rec.log_frame(F.make_frame(20), None)  # frames without analysis are fine too
    rec.close()
    back = read_recording(tmp_path / "d.rrd")
    assert [r.event.kind for r in back.events].count("pose.static") == 1
    assert len(back.frame_indices) == 21


def test_existing_file_is_never_overwritten(session):
    path = session[0]
    with pytest.raises(InputError, match="already exists"):
        SessionRecorder(path, meta=F.meta(), intrinsics=F.INTR)


def test_session_path_names_folder_by_participant_and_time(tmp_path):
    p = session_path(tmp_path, "P 07/x", 1797120000.0)
    assert p.name == "session.rrd" and p.parent.name == "P_07_x_20261213T000000Z"
    p.parent.mkdir()
    assert session_path(tmp_path, "P 07/x", 1797120000.0).parent.name.endswith("-2")
    rec = SessionRecorder(p.parent.with_name("other"), meta=F.meta(), intrinsics=F.INTR)  # a folder works too
    rec.close()
    assert rec.path.name == "session.rrd" and (rec.path.parent / "events.jsonl").is_file()


def test_quaternions_are_xyzw():
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 deg about z
    assert rotation_to_xyzw(R) == pytest.approx([0, 0, np.sqrt(0.5), np.sqrt(0.5)])
    assert np.linalg.norm(rotation_to_xyzw(np.diag([1.0, 1.0, -1.0]))) == pytest.approx(1.0)  # reflection fixed


def test_rrd_source_replays_frames_that_have_depth(session):
    path, recorder, _, rec = session
    src = open_source(f"rrd:{path}", realtime=False)
    assert isinstance(src, RrdSource) and src.kind == "file" and not src.is_live
    frames = list(src)
    assert [f.index for f in frames] == sorted(rec.depth_indices)
    for f in frames[:3]:
        orig = F.make_frame(f.index)
        assert f.t_s == pytest.approx(orig.t_s)
        assert np.abs(f.depth_m - orig.depth_m).max() <= 0.0005 + 1e-6  # millimetre PNG
        assert np.array_equal(f.depth_m == 0, orig.depth_m == 0)
        assert np.abs(f.rgb.astype(int) - orig.rgb).mean() < 4  # JPEG q80
    assert src.nominal_fps == pytest.approx(30 / 15, rel=0.01)
    other = CameraIntrinsics(fx=600, fy=600)
    assert open_source(f"rrd:{path}", realtime=False, intrinsics=other).intrinsics == other


def test_jsonl_is_plain_json_lines(session):
    path = session[0]
    lines = events_path_for(path).read_text().splitlines()
    assert all(json.loads(line)["v"] == 1 for line in lines)


def test_skeleton_baseline_logged_beside_ours(tmp_path):
    rec = SessionRecorder(tmp_path / "sk.rrd", meta=F.meta(), intrinsics=F.INTR)
    joints = {"head": np.array([0.0, -0.5, 2.0]), "neck": np.array([0.0, -0.3, 2.0]), "bad": np.array([np.nan, 0, 1])}
    for i in range(2):
        frame = F.make_frame(i)
        rec.log_frame(frame, None)
        rec.log_skeleton(frame, joints, [("head", "neck"), ("neck", "bad")], "II", 5, pose_id=1 if i else None)
    rec.log_skeleton(F.make_frame(2), {}, [], "UNKNOWN", None, reason="no person")
    rec.close()
    rows = read_recording(tmp_path / "sk.rrd").entity_rows
    assert rows[E.SKELETON_2D] == 3 and rows[E.SKELETON_JOINTS] == 3  # 2 skeletons + 1 Clear
    assert rows[E.SKELETON_LEVEL] == 2 and rows[E.SKELETON_FINER] == 2 and rows[E.SKELETON_POSES] == 1
    assert rows[E.SKELETON_STATUS] == 1
