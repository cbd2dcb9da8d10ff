"""EllipsoidConfig.profile_midline_parts: an upper trunk whose rows an arm bounds takes its front profile bisected at the midline."""

import numpy as np

from woz_console.perception.ellipsoid_config import EllipsoidConfig
from woz_console.perception.ellipsoids import fit_parts

ON = EllipsoidConfig(profile_midline_parts=("upper_trunk",))


def test_seeded_synthetic_round_trip_upper_trunk_class():
    # tuning seed 1, hold 2 (grasping the other elbow, 2.2 m), ground-truth labels: true
    # upper-trunk yaw -8.8 deg (N); the forearms and upper arms bound all but a few of its rows,
    # the moments alone read it past 15 deg (A); the rows bisected at the midline read it N
    from kinect_io.synthetic import evaluation_scenarios
    from woz_console.perception.nisa_features import trunk_orientation

    ev = evaluation_scenarios(seed=1, n_poses=30, per_person=5)
    frame = ev.open(realtime=False).read_frame(510)
    gt = frame.ground_truth
    up = np.asarray(gt.extra["up_cam"], float)
    assert gt.upper_trunk == "N" and gt.arm_config == "grasp_other_elbow"
    classes = []
    for config in (EllipsoidConfig(), ON):
        fits, _ = fit_parts(frame.depth_m, gt.labels, frame.intrinsics, config=config, up_cam=up)
        classes.append(trunk_orientation(fits["upper_trunk"], up, name="upper trunk").value)
    assert classes == ["A", "N"], classes
