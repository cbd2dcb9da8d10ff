"""EllipsoidConfig.profile_midline_parts: an upper trunk whose rows an arm bounds takes its front profile bisected at the midline."""

from woz_console.perception.ellipsoid_config import EllipsoidConfig

# (the shoulders' band, which takes these frames first when on, off in both)
OFF = EllipsoidConfig(shoulder_band_parts=())
ON = EllipsoidConfig(profile_midline_parts=("upper_trunk",), shoulder_band_parts=())


def test_seeded_synthetic_round_trip_upper_trunk_class():
    # tuning seed 1, hold 2 (grasping the other elbow, 2.2 m), ground-truth labels: true
    # upper-trunk yaw -8.8 deg (N); the forearms and upper arms bound all but a few of its rows,
    # the moments alone read it past 15 deg (A); the rows bisected at the midline read it N
    from seeded_trunk_class import trunk_classes

    gt, classes = trunk_classes(1, 510, "upper_trunk", (OFF, ON))
    assert gt.upper_trunk == "N" and gt.arm_config == "grasp_other_elbow"
    assert classes == ["A", "N"], classes
