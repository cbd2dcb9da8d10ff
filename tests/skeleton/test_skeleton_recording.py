"""The recorder logs the skeleton baseline beside ours: joints (2D + 3D) and its level, readable back."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "recording"))
import recording_fakes as F  # noqa: E402  (the recorder's own test fixtures)

from woz_console.recording import entities as E  # noqa: E402
from woz_console.recording.reader import read_recording  # noqa: E402
from woz_console.recording.recorder import SessionRecorder  # noqa: E402
from woz_console.skeleton.overlay import BONES  # noqa: E402


def test_skeleton_joints_and_level_are_recorded(tmp_path):
    rec = SessionRecorder(tmp_path / "s.rrd", meta=F.meta(), intrinsics=F.INTR)
    joints = {"head": np.array([0.0, -0.5, 2.0]), "shoulder_center": np.array([0.0, -0.3, 2.0]),
              "shoulder_left": np.array([0.18, -0.3, 2.0])}
    for i in range(3):
        frame = F.make_frame(i)
        rec.log_frame(frame, None)
        rec.log_skeleton(frame, joints, BONES, "IV", 11, pose_id=4 if i == 2 else None)
    rec.log_skeleton(F.make_frame(3), {}, BONES, "UNKNOWN", None, reason="no single person")
    rec.close()
    back = read_recording(tmp_path / "s.rrd")
    rows = back.entity_rows
    assert rows.get(E.SKELETON_2D, 0) >= 3 and rows.get(E.SKELETON_JOINTS, 0) >= 3
    assert rows.get(E.SKELETON_LEVEL, 0) == 3 and rows.get(E.SKELETON_FINER, 0) == 3  # UNKNOWN: no scalar
    assert rows.get(E.SKELETON_POSES, 0) == 1
    assert back.clean_close


def test_console_hands_the_recorder_plain_joints_and_level():
    import threading

    from woz_console.app import ConsoleApp
    from woz_console.perception.types import Accessibility
    from woz_console.skeleton.baseline import SkeletonResult
    from woz_console.skeleton.joints import Skeleton

    calls = []

    class FakeRecorder:
        def log_skeleton(self, *args, **kwargs):
            calls.append((args, kwargs))

    app = ConsoleApp.__new__(ConsoleApp)  # only the recorder hook, no source / GUI
    app._lock, app._recorder = threading.RLock(), FakeRecorder()
    sk = Skeleton(0.1, 3, {"head": np.array([0.0, -0.5, 2.0])})
    result = SkeletonResult(0.1, 3, sk, None, None, None, Accessibility("III", 8))
    frame = F.make_frame(3)
    app._on_skeleton_result(frame, result, 5)
    [(args, kwargs)] = calls
    assert args[0] is frame and set(args[1]) == {"head"} and args[2] == BONES and args[3:] == ("III", 8)
    assert kwargs == {"pose_id": 5, "reason": ""}
