"""The comparison helper: the skeleton reads our static poses on their detection frames and keeps its own level."""

from types import SimpleNamespace

import numpy as np

from woz_console.perception.types import Accessibility, EllipsoidModel, Feature, NisaFeatures, StaticPose
from woz_console.skeleton.baseline import SkeletonResult, skeleton_static_pose
from woz_console.skeleton.compare import SkeletonAtStaticPoses


def _pose(pid, level="IV", finer=11, t_end=None):
    f = Feature("T")
    return StaticPose(pid, 0.0, 4.0, t_end, EllipsoidModel({"head": None}), NisaFeatures(f, f, f, f, f, f),
                      Accessibility(level, finer), 120)


class FakeBaseline:
    def __init__(self):
        self.calls = []

    def classify_static_pose(self, frame, foreground, pose, *, up_cam=None):
        self.calls.append((frame, up_cam))
        res = SkeletonResult(0.0, 0, None, None, None, None, Accessibility("II", 5), {"total_ms": 20.0})
        return skeleton_static_pose(pose, res), res


def test_reads_each_static_pose_once_with_our_vertical_and_keeps_its_level_at_the_end():
    fake = FakeBaseline()
    cmp_ = SkeletonAtStaticPoses(fake)
    init = SimpleNamespace(up_cam=(0.0, -1.0, 0.0))
    quiet = SimpleNamespace(ended_static_pose=None, new_static_pose=None, initialisation=init, foreground=None)
    assert cmp_.step("f0", quiet, 3, True) is None
    detected = SimpleNamespace(ended_static_pose=None, new_static_pose=_pose(7), initialisation=init, foreground=None)
    got = cmp_.step("f1", detected, 3, True)
    assert got.pose_id == 7 and got.accessibility == Accessibility("II", 5)
    assert got.features.upper_trunk.value == "UNKNOWN" and not got.model.parts  # no ellipsoids of ours leak in
    ended = SimpleNamespace(ended_static_pose=_pose(7, t_end=9.5), new_static_pose=None, initialisation=init,
                            foreground=None)
    cmp_.step("f2", ended, None, False)
    [(pose, hold, held)] = cmp_.poses
    assert pose.t_end == 9.5 and pose.accessibility.level == "II" and (hold, held) == (3, True)
    assert fake.calls == [("f1", (0.0, -1.0, 0.0))] and cmp_.timings_ms == [20.0]
    assert np.isfinite(cmp_.timings_ms[0])
