"""trunk_facing: a trunk's yaw from its rows' front-surface slopes, and which rows may be used."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ellipsoid_render import kinect_noise, render, trunk  # noqa: E402

from kinect_io.body import Ellipsoid  # noqa: E402
from kinect_io.frames import CameraIntrinsics  # noqa: E402
from woz_console.perception.trunk_facing import (FacingFailure, clean_rows, facing_normal,  # noqa: E402
                                                 front_profile_yaw, rotate_about_vertical, trunk_yaw_deg)

INTR = CameraIntrinsics()
UP = np.array([0.0, -1.0, 0.0])
ARMS = (4, 5, 6, 7)


def _scene(yaw_deg, z, *, arm=None, seed=0, radii=(0.22, 0.17, 0.12)):
    ut = trunk((0.05, 0.0, z), yaw_deg, radii=radii)
    items = [(2, ut, "cylinder")]
    if arm is not None:
        items.append((5, arm))
    depth, lab = render(items)
    return kinect_noise(depth, np.random.default_rng(seed)), lab, ut


@pytest.mark.parametrize("yaw, z", [(0.0, 1.5), (1.5, 2.5), (-2.0, 3.0), (9.0, 2.0), (-10.0, 2.8)])
def test_elliptic_cylinder_yaw_round_trip(yaw, z):
    # An elliptic cylinder (breadth 0.17, depth 0.12 m) turned by `yaw` about the vertical: the
    # rows' slopes and curvature give its yaw back. The sign follows trunk_yaw_deg (+ = the
    # trunk turned toward the person's left).
    depth, lab, ut = _scene(yaw, z, seed=int(10 * z))
    est = front_profile_yaw(depth, lab, 2, INTR, UP, occluders=ARMS, depth_ratio=0.12 / 0.17)
    truth = trunk_yaw_deg(facing_normal(ut, UP)[0], ut.center_m, UP)
    assert est, est
    assert abs(est.yaw_deg - truth) < 1.5, (est, truth)
    assert est.n_rows > 20


def test_rows_bounded_by_an_arm_are_not_used():
    # An upper arm in front of the trunk's right flank hides that contour on its rows: they are
    # not "clean"; the rows above and below it are.
    arm = Ellipsoid(np.array([-0.1, 0.0, 1.85]), np.array([0.1, 0.05, 0.05]), np.eye(3)[:, [1, 0, 2]] * [1, 1, -1])
    depth, lab, ut = _scene(0.0, 2.0, arm=arm)
    rows_arm = np.nonzero((lab == 5).any(axis=1))[0]
    rows_trunk = np.nonzero((lab == 2).any(axis=1))[0]
    ok = clean_rows(lab, 2, ARMS)
    assert not ok[rows_arm].any()
    assert ok[np.setdiff1d(rows_trunk, rows_arm)].mean() > 0.9
    est = front_profile_yaw(depth, lab, 2, INTR, UP, occluders=ARMS, depth_ratio=0.12 / 0.17)
    truth = trunk_yaw_deg(facing_normal(ut, UP)[0], ut.center_m, UP)  # 1.4 deg: off the optical axis
    assert est and abs(est.yaw_deg - truth) < 1.0


def test_no_clean_row_is_a_failure_value():
    # The arm covers the trunk's flank over its whole height: no row has both contours.
    arm = Ellipsoid(np.array([-0.12, 0.0, 1.85]), np.array([0.4, 0.05, 0.05]), np.eye(3)[:, [1, 0, 2]] * [1, 1, -1])
    arm = Ellipsoid(arm.center_m, arm.radii_m, np.stack([np.array([0, 1.0, 0]), np.array([1.0, 0, 0]),
                                                         np.array([0, 0, -1.0])], 1))
    depth, lab, _ = _scene(0.0, 2.0, arm=arm)
    est = front_profile_yaw(depth, lab, 2, INTR, UP, occluders=ARMS, depth_ratio=0.7)
    assert isinstance(est, FacingFailure) and not est
    assert "rows" in est.reason


def test_beyond_the_small_yaw_range_is_a_failure_value():
    depth, lab, _ = _scene(35.0, 2.0)
    est = front_profile_yaw(depth, lab, 2, INTR, UP, occluders=ARMS, depth_ratio=0.12 / 0.17)
    assert not est and "small-yaw" in est.reason


def test_rotate_about_vertical_adds_to_the_yaw():
    ut = trunk((0.3, 0.0, 2.0), 4.0)
    turned = rotate_about_vertical(ut, UP, -6.5)
    y0 = trunk_yaw_deg(facing_normal(ut, UP)[0], ut.center_m, UP)
    y1 = trunk_yaw_deg(facing_normal(turned, UP)[0], turned.center_m, UP)
    assert y1 == pytest.approx(y0 - 6.5, abs=1e-6)
    assert np.allclose(turned.center_m, ut.center_m) and np.allclose(turned.radii_m, ut.radii_m)


def _rot_z(deg):
    a = np.radians(deg)
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])


@pytest.mark.parametrize("yaw", [0.0, 8.0])
def test_a_trunk_leaning_sideways_is_cut_across_its_own_axis(yaw):
    # A trunk leaning 15 deg sideways: image rows cross its flat ends obliquely (one side of a
    # row is cut short by the end, the other is not); slices across its image axis are whole
    # cross-sections. The yaw is measured about the vertical either way.
    base = trunk((0.0, 0.0, 2.2), yaw, radii=(0.2, 0.17, 0.12))
    ut = Ellipsoid(base.center_m, base.radii_m, _rot_z(15.0) @ base.R)
    depth, lab = render([(2, ut, "cylinder")])
    depth = kinect_noise(depth, np.random.default_rng(3))
    truth = trunk_yaw_deg(facing_normal(ut, UP)[0], ut.center_m, UP)
    axis_uv = INTR.project(np.stack([ut.center_m, ut.center_m + 0.1 * ut.R[:, 0] * np.sign(-ut.R[1, 0])]))
    d = axis_uv[1] - axis_uv[0]
    est = front_profile_yaw(depth, lab, 2, INTR, UP, occluders=ARMS, depth_ratio=0.12 / 0.17,
                            axis_px=(d[0] / np.linalg.norm(d), d[1] / np.linalg.norm(d)))
    assert est and abs(est.yaw_deg - truth) < 1.5, (est, truth)


def _hide_flank_except(depth, lab, keep_rows):
    # an arm (label 5) in front of the trunk's left image flank on every trunk row but keep_rows
    depth, lab = depth.copy(), lab.copy()
    for r in np.nonzero((lab == 2).any(axis=1))[0]:
        if r in keep_rows:
            continue
        c = int(np.nonzero(lab[r] == 2)[0][0])
        lab[r, c - 3:c] = 5
        depth[r, c - 3:c] = depth[r, c] - 0.05
    return depth, lab


def test_three_clean_rows_give_a_profile_two_do_not():
    # FacingConfig.min_rows = 3: the fewest rows whose median slope rejects one outlying row.
    # Arms across the chest (grasping the other elbow) leave a trunk 3-4 rows bounded by its own
    # contour; their profile is still far better than the moments alone.
    depth, lab, ut = _scene(9.0, 2.0, seed=3)
    truth = trunk_yaw_deg(facing_normal(ut, UP)[0], ut.center_m, UP)
    rows = np.nonzero((lab == 2).any(axis=1))[0]
    mid = int(rows[len(rows) // 2])
    d3, l3 = _hide_flank_except(depth, lab, {mid - 20, mid, mid + 20})
    est = front_profile_yaw(d3, l3, 2, INTR, UP, occluders=ARMS, depth_ratio=0.12 / 0.17)
    assert est and est.n_rows == 3 and abs(est.yaw_deg - truth) < 3.0, (est, truth)
    d2, l2 = _hide_flank_except(depth, lab, {mid - 20, mid + 20})
    est2 = front_profile_yaw(d2, l2, 2, INTR, UP, occluders=ARMS, depth_ratio=0.12 / 0.17)
    assert not est2 and "rows" in est2.reason


@pytest.mark.parametrize("yaw", [8.0, -6.0, 0.0])
def test_rows_an_arm_bounds_are_bisected_at_the_midline(yaw):
    # An arm covers the trunk's right flank over its whole height (arms beside or across the
    # chest): no row is bounded by the trunk's own contour on both sides, so the profile has no
    # estimate; with the trunk's midline given, those rows are bisected there and read its yaw.
    arm = Ellipsoid(np.array([-0.12, 0.0, 1.85]), np.array([0.4, 0.05, 0.05]),
                    np.stack([np.array([0, 1.0, 0]), np.array([1.0, 0, 0]), np.array([0, 0, -1.0])], 1))
    depth, lab, ut = _scene(yaw, 2.0, arm=arm, seed=3)
    assert not front_profile_yaw(depth, lab, 2, INTR, UP, occluders=ARMS, depth_ratio=0.12 / 0.17)
    ends = INTR.project(np.stack([ut.center_m + [0.0, -0.2, 0.0], ut.center_m + [0.0, 0.2, 0.0]]))
    midline = ((float(ends[0, 0]), float(ends[0, 1])), (float(ends[1, 0]), float(ends[1, 1])))
    est = front_profile_yaw(depth, lab, 2, INTR, UP, occluders=ARMS, depth_ratio=0.12 / 0.17, midline_px=midline)
    truth = trunk_yaw_deg(facing_normal(ut, UP)[0], ut.center_m, UP)
    assert est, est
    assert abs(est.yaw_deg - truth) < 2.0, (est, truth)
