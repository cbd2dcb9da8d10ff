"""The live skeleton worker (console toggle) and the overlay: static-pose frames always classified, newest wins, clean stop."""

import threading
from dataclasses import dataclass

import numpy as np

from kinect_io.frames import RGBDFrame
from woz_console.perception.types import Accessibility, Foreground
from woz_console.skeleton.baseline import SkeletonResult
from woz_console.skeleton.joints import Skeleton
from woz_console.skeleton.live import LiveSkeleton
from woz_console.skeleton.overlay import draw_skeleton, level_text


class FakeBaseline:
    """Stands in for BlazePose (no model needed): level IV, finer = frame index, joints at 2 m."""

    def __init__(self):
        self.seen = []
        self.gate = threading.Event()
        self.gate.set()
        self.busy = threading.Event()

    def process(self, frame, foreground, *, up_cam=None):
        self.busy.set()
        self.gate.wait(5)
        self.seen.append(frame.index)
        sk = Skeleton(frame.t_s, frame.index, {"head": np.array([0.0, -0.5, 2.0]),
                                               "shoulder_center": np.array([0.0, -0.3, 2.0])})
        return SkeletonResult(frame.t_s, frame.index, sk, None, None, None, Accessibility("IV", frame.index))


@dataclass
class _Pose:
    pose_id: int


@dataclass
class _Result:
    foreground: Foreground
    new_static_pose: object = None
    initialisation: object = None


def _frame(i):
    return RGBDFrame(np.zeros((480, 640, 3), np.uint8), np.zeros((480, 640), np.float32), i / 30, i)


def test_worker_keeps_every_static_pose_frame_and_only_the_newest_other(tmp_path):
    fake = FakeBaseline()
    recorded = []
    live = LiveSkeleton(make_baseline=lambda: fake, on_result=lambda f, r, pid: recorded.append((f.index, pid)))
    fg = Foreground(np.ones((480, 640), bool), True)
    try:
        live.submit(_frame(0), _Result(fg))  # disabled: ignored
        assert live.set_enabled(True) == ""
        fake.gate.clear()  # hold the worker while frames pile up
        live.submit(_frame(1), _Result(fg))
        assert fake.busy.wait(5)  # the worker is inside frame 1
        for i in range(2, 10):
            live.submit(_frame(i), _Result(fg, new_static_pose=_Pose(7)) if i == 5 else _Result(fg))
        fake.gate.set()
        for _ in range(100):
            if 7 in live.view().pose_levels and live.view().latest is not None and live.view().latest.frame_index == 9:
                break
            threading.Event().wait(0.02)
        v = live.view()
        assert v.pose_levels[7] == Accessibility("IV", 5)  # the static-pose frame was classified
        assert 9 in fake.seen and not set(range(2, 5)) & set(fake.seen)  # older frames were replaced
        assert (5, 7) in recorded
        live.set_enabled(False)
        assert not live.enabled and live.view().latest is None
    finally:
        live.close()
    assert live._thread is None or not live._thread.is_alive()


def test_enabling_without_the_model_says_why():
    def broken():
        raise RuntimeError("the skeleton baseline needs the optional extra: pip install -e '.[skeleton]'")

    live = LiveSkeleton(make_baseline=broken)
    assert "optional extra" in live.set_enabled(True)
    assert not live.enabled and "optional extra" in live.view().error
    live.close()


def test_overlay_draws_joined_joints_and_level_text():
    from kinect_io.frames import CameraIntrinsics

    rgb = np.zeros((480, 640, 3), np.uint8)
    res = FakeBaseline().process(_frame(3), None)
    out = draw_skeleton(rgb, res, CameraIntrinsics())
    assert out is not rgb and rgb.sum() == 0 and out.sum() > 0
    # the bone head -> shoulder centre is drawn between their projections (u = 319.5)
    v_head, v_sc = int(239.5 - 0.5 * 525 / 2), int(239.5 - 0.3 * 525 / 2)
    assert out[(v_head + v_sc) // 2, 319:321].any()
    assert draw_skeleton(rgb, None, CameraIntrinsics()) is rgb
    assert level_text(Accessibility("IV", 11)) == "IV (11)"
    assert level_text(Accessibility("UNKNOWN", None, "no pose")) == "UNKNOWN: no pose"


def test_console_line_shows_both_levels_and_whether_they_agree():
    from woz_console.perception.types import EllipsoidModel, Feature, NisaFeatures, StaticPose
    from woz_console.skeleton.live import SkeletonView
    from woz_console.skeleton.overlay import skeleton_html

    f = Feature("T")
    ours = StaticPose(3, 0.0, 4.0, None, EllipsoidModel({}), NisaFeatures(f, f, f, f, f, f), Accessibility("IV", 11), 9)
    view = SkeletonView(enabled=True, latest=None, pose_levels={3: Accessibility("II", 5)})
    text = skeleton_html(view, ours)
    assert "skeleton II (5) vs ours IV (11)" in text and "disagree" in text
    assert "off" in skeleton_html(SkeletonView(enabled=False, error="model missing"), ours)
