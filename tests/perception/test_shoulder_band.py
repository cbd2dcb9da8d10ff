"""EllipsoidConfig.shoulder_band_parts: an upper trunk whose chest contour arms hide takes its yaw from the shoulders' band."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ellipsoid_render import kinect_noise, render, trunk  # noqa: E402

from kinect_io.body import Ellipsoid  # noqa: E402
from kinect_io.frames import CameraIntrinsics  # noqa: E402
from woz_console.perception.ellipsoid_config import EllipsoidConfig  # noqa: E402
from woz_console.perception.trunk_facing import facing_normal, front_profile_yaw, trunk_yaw_deg  # noqa: E402

INTR = CameraIntrinsics()
UP = np.array([0.0, -1.0, 0.0])
ARMS = (4, 5, 6, 7)
OFF = EllipsoidConfig(shoulder_band_parts=())


@pytest.mark.parametrize("yaw", [7.0, -5.0])
def test_the_top_share_of_slices_alone_reads_the_yaw(yaw):
    # An arm covers the trunk's right flank over its whole height; bisected at the midline, the
    # top 30 % of the slices (the shoulders' band) read the trunk's yaw on their own.
    arm = Ellipsoid(np.array([-0.12, 0.0, 1.85]), np.array([0.4, 0.05, 0.05]),
                    np.stack([np.array([0, 1.0, 0]), np.array([1.0, 0, 0]), np.array([0, 0, -1.0])], 1))
    ut = trunk((0.05, 0.0, 2.0), yaw)
    depth, lab = render([(2, ut, "cylinder"), (5, arm)])
    depth = kinect_noise(depth, np.random.default_rng(4))
    ends = INTR.project(np.stack([ut.center_m + [0.0, -0.2, 0.0], ut.center_m + [0.0, 0.2, 0.0]]))
    midline = ((float(ends[0, 0]), float(ends[0, 1])), (float(ends[1, 0]), float(ends[1, 1])))
    kw = dict(occluders=ARMS, depth_ratio=0.12 / 0.17, midline_px=midline)
    whole = front_profile_yaw(depth, lab, 2, INTR, UP, **kw)
    band = front_profile_yaw(depth, lab, 2, INTR, UP, top_share=0.3, **kw)
    truth = trunk_yaw_deg(facing_normal(ut, UP)[0], ut.center_m, UP)
    assert whole and band, (whole, band)
    assert band.n_slices == int(np.ceil(0.3 * whole.n_slices)) and band.n_rows <= band.n_slices
    assert abs(band.yaw_deg - truth) < 2.5, (band, truth)


@pytest.mark.parametrize("seed, frame, truth, off, on", [
    # tuning seed 5 hold 16: grasping the other elbow at 2.6 m, true upper-trunk yaw -10.5 deg;
    # the moments read -0.2 (T), the shoulders' band -10.1 (N)
    (5, 3630, "N", "T", "N"),
    # tuning seed 14 hold 9: arms crossed in front at 3.3 m, true -1.0 deg; 7 of the trunk's 37
    # slices give its own profile, with the moments 6.1 deg (N); with the band 0.5 (T)
    (14, 2040, "T", "N", "T"),
])
def test_seeded_synthetic_round_trip_upper_trunk_class(seed, frame, truth, off, on):
    from seeded_trunk_class import trunk_classes

    gt, classes = trunk_classes(seed, frame, "upper_trunk", (OFF, EllipsoidConfig()))
    assert gt.upper_trunk == truth
    assert classes == [off, on], classes


def test_mix_share_takes_the_band_for_a_half_visible_chest():
    # EllipsoidConfig.shoulder_band_mix_share: tuning seed 1 hold 22 (both hands behind the back,
    # 2.5 m), ground-truth labels: the trunk's own profile has between 0.3 and 0.6 of its slices,
    # so without the option the moments and that profile give its yaw; with it (the default) the
    # shoulders' band takes part (the fit carries its note, the yaw moves).
    from kinect_io.synthetic import evaluation_scenarios
    from woz_console.perception.ellipsoids import fit_parts

    frame = evaluation_scenarios(seed=1, n_poses=30, per_person=5).open(realtime=False).read_frame(4875)
    up = np.asarray(frame.ground_truth.extra["up_cam"], float)
    yaws, notes = [], []
    for config in (EllipsoidConfig(shoulder_band_mix_share=None), EllipsoidConfig()):
        fits, _ = fit_parts(frame.depth_m, frame.ground_truth.labels, frame.intrinsics, config=config, up_cam=up)
        e = fits["upper_trunk"]
        yaws.append(trunk_yaw_deg(facing_normal(e, up)[0], e.center_m, up))
        notes.append(getattr(e, "note", ""))
    assert "shoulders' band" not in notes[0] and "shoulders' band" in notes[1], notes
    assert abs(yaws[1] - yaws[0]) > 3.0, yaws
