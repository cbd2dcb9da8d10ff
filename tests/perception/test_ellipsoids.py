"""Ellipsoid fit [II-F] round trips: render known front surfaces, add seeded noise, fit, compare."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ellipsoid_render import kinect_noise, render, rot_y, trunk  # noqa: E402

from kinect_io.body import Ellipsoid
from kinect_io.frames import CameraIntrinsics
from woz_console.perception.ellipsoids import FitFailure, fit_ellipsoid, fit_parts
from woz_console.perception.reverse_tree import build_model
from woz_console.perception.part_points import depth_noise_var, part_points

INTR = CameraIntrinsics()


def _fit(e, rng, label=2, part="head", noise=True, shape="ellipsoid"):
    # part "head" = the ellipsoid surface model; trunks use the cylinder model
    depth, lab = render([(label, e, shape)])
    if noise:
        depth = kinect_noise(depth, rng)
    pts, mask = part_points(depth, lab, label, INTR, max_points=2500)
    return fit_ellipsoid(pts, noise_var_m2=depth_noise_var(depth, mask), part=part)


def _axis_angle_deg(a, b):
    return float(np.degrees(np.arccos(min(1.0, abs(float(a @ b)) / np.linalg.norm(a) / np.linalg.norm(b)))))


@pytest.mark.parametrize("z", [1.5, 2.5, 3.5])
@pytest.mark.parametrize("yaw", [0.0, 12.0, 30.0])
def test_trunk_round_trip(z, yaw):
    rng = np.random.default_rng(int(z * 10 + yaw))
    e = trunk((0.05, 0.1, z), yaw)
    f = _fit(e, rng)
    assert isinstance(f, Ellipsoid)
    assert np.linalg.norm(f.center_m - e.center_m) < 0.02  # depth-axis bias corrected
    assert np.allclose(f.radii_m, e.radii_m, rtol=0.1)
    for k in range(3):
        # horizontal axes (the yaw): 3 deg to 2.5 m, 5 deg at 3.5 m (sensor noise ~2 cm there)
        assert _axis_angle_deg(f.R[:, k], e.R[:, k]) < (3.0 if k == 0 or z <= 2.5 else 5.0)


def test_naive_moments_would_be_biased():
    # Guard: the front-surface correction matters — the points' own mean is far in front.
    e = trunk((0.0, 0.0, 2.0))
    depth, lab = render([(2, e)])
    pts, _ = part_points(depth, lab, 2, INTR, max_points=2500)
    assert e.center_m[2] - pts[:, 2].mean() > 0.06
    f = fit_ellipsoid(pts, part="head")
    assert abs(f.center_m[2] - e.center_m[2]) < 0.015


@pytest.mark.parametrize("z, yaw", [(1.5, 0.0), (2.0, 12.0), (3.0, 20.0), (2.5, 35.0)])
def test_elliptic_cylinder_trunk_round_trip(z, yaw):
    # Trunks are fitted with the elliptic-cylinder surface model (a torso's cross-section is
    # about constant along its axis): render one, recover its axes and semi-axes.
    rng = np.random.default_rng(int(z * 10 + yaw))
    e = trunk((0.0, 0.0, z), yaw, radii=(0.2, 0.17, 0.12))
    f = _fit(e, rng, part="upper_trunk", shape="cylinder")
    assert isinstance(f, Ellipsoid)
    assert np.linalg.norm(f.center_m - e.center_m) < 0.02
    assert np.allclose(f.radii_m, e.radii_m, rtol=0.15)  # perspective is approximate for cylinders
    for k in range(3):
        assert _axis_angle_deg(f.R[:, k], e.R[:, k]) < 4.0


def test_forearm_round_trip():
    rng = np.random.default_rng(7)
    R = rot_y(20) @ np.stack([np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0])], 1)
    e = Ellipsoid(np.array([0.1, 0.2, 2.0]), np.array([0.14, 0.04, 0.035]), R)
    f = _fit(e, rng, label=6, part="left_lower_arm")
    assert isinstance(f, Ellipsoid)
    assert np.linalg.norm(f.center_m - e.center_m) < 0.02
    assert abs(f.radii_m[0] - 0.14) < 0.015
    assert _axis_angle_deg(f.R[:, 0], e.R[:, 0]) < 4.0


def test_outliers_are_gated_out():
    rng = np.random.default_rng(11)
    e = trunk((0.0, 0.0, 2.0), 10.0)
    depth, lab = render([(2, e)])
    depth = kinect_noise(depth, rng)
    pts, mask = part_points(depth, lab, 2, INTR, max_points=2500)
    # 5 % mislabelled pixels of something 0.4 m in front (e.g. a hand)
    bad = pts[rng.choice(len(pts), 35, replace=False)] - np.array([0.0, 0.0, 0.4])
    f = fit_ellipsoid(np.vstack([pts, bad]), noise_var_m2=depth_noise_var(depth, mask), part="head")
    assert np.linalg.norm(f.center_m - e.center_m) < 0.025
    assert np.allclose(f.radii_m, e.radii_m, rtol=0.12)


def test_too_few_points_is_a_failure_value():
    f = fit_ellipsoid(np.random.default_rng(0).normal(size=(5, 3)) + [0, 0, 2])
    assert isinstance(f, FitFailure) and not f and "too few" in f.reason


def test_model_estimates_occluded_parts_from_adjoining_ones():
    rng = np.random.default_rng(5)
    ut = trunk((0.0, 0.0, 2.0))
    lt = trunk((0.0, 0.3, 2.0), radii=(0.12, 0.16, 0.11))
    head = Ellipsoid(np.array([0.0, -0.38, 2.0]), np.array([0.115, 0.09, 0.09]), np.eye(3)[:, [1, 0, 2]] * [1, 1, -1])
    # the person's left arm hangs on the image's right (+x); the right arm is hidden
    lua = Ellipsoid(np.array([0.21, -0.07, 2.0]), np.array([0.15, 0.045, 0.045]), np.eye(3)[:, [1, 0, 2]] * [1, 1, -1])
    depth, lab = render([(1, head), (2, ut), (3, lt), (4, lua)])
    depth = kinect_noise(depth, rng)
    fits, _ = fit_parts(depth, lab, INTR)
    assert isinstance(fits["upper_trunk"], Ellipsoid) and isinstance(fits["right_lower_arm"], FitFailure)
    model = build_model(fits, up_cam=np.array([0.0, -1.0, 0.0]))
    assert set(model.parts) == {"head", "upper_trunk", "lower_trunk", "left_upper_arm", "right_upper_arm",
                                "left_lower_arm", "right_lower_arm"}
    assert not model.parts["upper_trunk"].estimated and model.parts["right_upper_arm"].estimated
    # the estimated right arm hangs on the person's right, i.e. the image's left (x < 0)
    assert model.parts["right_upper_arm"].center_m[0] < -0.1
    assert model.parts["right_lower_arm"].center_m[1] > model.parts["right_upper_arm"].center_m[1]
    # the estimated left lower arm hangs below the fitted left upper arm
    assert model.parts["left_lower_arm"].estimated
    assert model.parts["left_lower_arm"].center_m[1] > lua.center_m[1] + 0.1


@pytest.mark.parametrize("z", [1.5, 3.0])
def test_short_wide_lower_trunk_fallback_depth_is_against_its_breadth(z):
    # The lower trunk (waist -> hips) is shorter than it is broad: when its measured depth is
    # not trusted (here: forced), the anthropometric depth must scale its breadth, not its
    # half-height -- else its centre sits several cm too near and every pose leans back.
    from woz_console.perception.ellipsoids import EllipsoidConfig

    rng = np.random.default_rng(int(z * 10))
    # cylinder axis (column 0) vertical with half-height 0.07; breadth 0.155 across, depth 0.12
    R = np.stack([np.array([0, -1.0, 0]), np.array([1.0, 0, 0]), np.array([0, 0, 1.0])], 1)
    e = Ellipsoid(np.array([0.02, 0.3, z]), np.array([0.07, 0.155, 0.12]), R)
    depth, lab = render([(3, e, "cylinder")])
    depth = kinect_noise(depth, rng)
    pts, mask = part_points(depth, lab, 3, INTR, max_points=2500)
    forced = EllipsoidConfig(depth_ratio_ranges={"lower_trunk": (9.0, 0.0)})  # always the fallback
    up = np.array([0.0, -1.0, 0.0])
    f = fit_ellipsoid(pts, noise_var_m2=depth_noise_var(depth, mask), part="lower_trunk", config=forced, up_cam=up)
    assert isinstance(f, Ellipsoid)
    # depth ratio 0.78 x breadth 0.155 = 0.121 (true 0.12): the centre within 1.5 cm
    assert abs(f.center_m[2] - e.center_m[2]) < 0.015
    g = fit_ellipsoid(pts, noise_var_m2=depth_noise_var(depth, mask), part="lower_trunk", config=forced)
    assert e.center_m[2] - g.center_m[2] > 0.03  # without the vertical: against the half-height


def test_trunk_depth_beyond_anthropometry_is_replaced():
    # A depth extent beyond the trunk's anthropometric range (an arm or a mixed-pixel rim behind
    # one side) is not measured: the yaw then rests on the depth/lateral correlation. With the
    # session-1 range (0.4-2.5 x breadth) the slab below flipped the thin axis (yaw ~83 deg).
    from woz_console.perception.ellipsoids import EllipsoidConfig
    from woz_console.perception.nisa_features import facing_normal, trunk_yaw_deg

    up = np.array([0.0, -1.0, 0.0])
    rng = np.random.default_rng(3)
    e = trunk((0.0, 0.1, 2.0), 20.0)
    depth, lab = render([(2, e, "cylinder")])
    pts, _ = part_points(kinect_noise(depth, rng), lab, 2, INTR, max_points=2500)
    side = pts[pts[:, 0] > np.percentile(pts[:, 0], 85)] + np.array([0.0, 0.0, 0.12])
    bad = np.vstack([pts, side])
    yaws = []
    for cfg in (EllipsoidConfig(), EllipsoidConfig(depth_ratio_ranges={})):
        f = fit_ellipsoid(bad, part="upper_trunk", config=cfg, up_cam=up)
        n, _ = facing_normal(f, up)
        yaws.append(trunk_yaw_deg(n, f.center_m, up))
    assert abs(yaws[0] - 20.0) < 5.0
    assert abs(yaws[1] - 20.0) > 30.0  # guard: the slab does break an unconstrained fit


def test_clip_symmetric_keeps_the_slice_symmetric_where_an_arm_hides_one_end():
    from woz_console.perception.part_points import clip_symmetric

    H, W = 60, 80
    trunk = np.zeros((H, W), bool)
    trunk[10:50, 20:61] = True  # midline at column 40
    arm = np.zeros((H, W), bool)
    arm[20:30, 14:28] = True  # covers the trunk's left end on rows 20-29
    trunk &= ~arm
    out = clip_symmetric(trunk, arm, (0, 0), ((40.0, 0.0), (40.0, 59.0)))
    for r in range(20, 30):
        cols = np.nonzero(out[r])[0]
        assert cols[0] == 28 and cols[-1] == 52  # 12 px either side of column 40
    assert (out[10:20] == trunk[10:20]).all() and (out[30:50] == trunk[30:50]).all()
    # an arm beside a trunk end that is already the shorter side clips nothing else
    assert (clip_symmetric(trunk, np.zeros_like(arm), (0, 0), ((40.0, 0.0), (40.0, 59.0))) == trunk).all()


def test_arm_across_one_side_of_the_chest_does_not_turn_the_trunk():
    # A trunk facing the camera with an upper arm lying in front of its right side (not
    # enclosed: the trunk's edge is hidden): its moments alone turn it; clipped symmetric about
    # the head -> lower trunk midline they do not.
    from woz_console.perception.ellipsoids import EllipsoidConfig
    from woz_console.perception.nisa_features import facing_normal, trunk_yaw_deg

    rng = np.random.default_rng(11)
    z = 2.2
    ut = trunk((0.0, 0.05, z), 0.0, radii=(0.22, 0.16, 0.12))
    lt = trunk((0.0, 0.33, z - 0.01), 0.0, radii=(0.14, 0.155, 0.11))  # long axis listed first
    head = Ellipsoid(np.array([0.0, -0.32, z - 0.02]), np.array([0.11, 0.08, 0.09]), np.eye(3))
    arm = Ellipsoid(np.array([-0.14, 0.02, z - 0.16]), np.array([0.32, 0.045, 0.045]), np.eye(3)[:, [1, 0, 2]] * [1, 1, -1])
    depth, lab = render([(2, ut, "cylinder"), (3, lt, "cylinder"), (1, head), (5, arm)])
    depth = kinect_noise(depth, rng)
    up = np.array([0.0, -1.0, 0.0])
    yaws = []
    for sym in (True, False):
        # (the shoulders' band off: this is the symmetric clip's test)
        fits, _ = fit_parts(depth, lab, INTR, config=EllipsoidConfig(symmetric_trunks=sym, shoulder_band_parts=()),
                            up_cam=up)
        e = fits["upper_trunk"]
        n, _ = facing_normal(e, up)
        yaws.append(trunk_yaw_deg(n, e.center_m, up))
    assert abs(yaws[0]) < 4.0  # measured 2.4 deg
    assert abs(yaws[1]) > 10.0  # guard: the occlusion does turn the plain fit (measured 13.9 deg)


def test_trunk_yaw_is_the_weighted_mean_of_moments_and_front_profile():
    # EllipsoidConfig.facing_profile_weight: the fitted trunk's thin axis is turned about the
    # vertical to (1 - w) x its moment yaw + w x trunk_facing's front-profile yaw.
    from woz_console.perception.ellipsoids import EllipsoidConfig
    from woz_console.perception.trunk_facing import facing_normal, front_profile_yaw, trunk_yaw_deg

    rng = np.random.default_rng(5)
    z = 2.4
    ut = trunk((0.05, 0.05, z), 6.0, radii=(0.22, 0.16, 0.12))
    lt = trunk((0.05, 0.33, z - 0.01), 6.0, radii=(0.14, 0.155, 0.11))
    depth, lab = render([(2, ut, "cylinder"), (3, lt, "cylinder")])
    depth = kinect_noise(depth, rng)
    up = np.array([0.0, -1.0, 0.0])
    yaws = {}
    for w in (0.0, 0.5, 1.0):
        fits, _ = fit_parts(depth, lab, INTR, config=EllipsoidConfig(facing_profile_weight=w), up_cam=up)
        e = fits["upper_trunk"]
        yaws[w] = trunk_yaw_deg(facing_normal(e, up)[0], e.center_m, up)
        assert np.allclose(e.center_m, fits["upper_trunk"].center_m)
    profile = front_profile_yaw(depth, lab, 2, INTR, up, occluders=(4, 5, 6, 7), depth_ratio=0.75)
    assert profile
    assert yaws[1.0] == pytest.approx(profile.yaw_deg, abs=1e-6)
    assert yaws[0.5] == pytest.approx(0.5 * (yaws[0.0] + yaws[1.0]), abs=1e-6)
    truth = trunk_yaw_deg(facing_normal(ut, up)[0], ut.center_m, up)
    assert abs(yaws[0.5] - truth) < 2.0


def _noisy_cylinder_trunk(center_m, yaw_deg, radii_m):
    """A cylinder trunk (label 3) turned yaw_deg about the vertical, rendered with Kinect v1
    noise seeded by the yaw: (up_cam, the true ellipsoid, depth_m, labels)."""
    e = trunk(center_m, yaw_deg, radii=radii_m)
    depth, lab = render([(3, e, "cylinder")])
    return np.array([0.0, -1.0, 0.0]), e, kinect_noise(depth, np.random.default_rng(int(yaw_deg))), lab


@pytest.mark.parametrize("yaw", [0.0, 12.0, 35.0])
def test_anthropometric_depth_of_a_turned_section_keeps_its_yaw(yaw):
    # The lower trunk's depth is always depth_ratio x breadth. Seen turned, its projected
    # breadth shrinks and its depth slope grows: the fallback must be the turned section's
    # (section_geometry.section_depth2), or a lower trunk turned 35 deg reads ~25 deg.
    from woz_console.perception.section_geometry import section_depth2
    from woz_console.perception.nisa_features import facing_normal, trunk_yaw_deg

    # breadth 0.155, depth 0.78 x 0.155 (the default lower-trunk ratio); half-height 0.2, so that
    # the vertical axis is not confused with the others
    up, _, depth, lab = _noisy_cylinder_trunk((0.0, 0.2, 3.0), yaw, (0.2, 0.155, 0.78 * 0.155))
    # every pixel: a lattice subsample drops or keeps the steep receding flank's last column,
    # which moves a turned section's depth slope (~15 % at 35 deg here)
    pts, mask = part_points(depth, lab, 3, INTR, max_points=100000)
    f = fit_ellipsoid(pts, noise_var_m2=depth_noise_var(depth, mask), part="lower_trunk", up_cam=up)
    n, _ = facing_normal(f, up)
    # (the projected-breadth fallback read 23 deg at 35)
    assert abs(abs(trunk_yaw_deg(n, f.center_m, up)) - yaw) < (2.5 if yaw < 20 else 6.0)
    # the closed form: an unturned section is ratio^2 x its breadth^2; a turned one is A^2 B^2 / q
    assert section_depth2(0.02, 0.0, 0.78) == pytest.approx(0.78 ** 2 * 0.02)
    t = np.radians(35.0)
    q = np.cos(t) ** 2 + 0.78 ** 2 * np.sin(t) ** 2
    k = (1 - 0.78 ** 2) * np.sin(t) * np.cos(t) / q
    assert section_depth2(q, k, 0.78) == pytest.approx(0.78 ** 2 / q)


def test_trunk_block_means_read_the_yaw_of_every_pixel_wherever_the_lattice_falls():
    # The trunks' points beyond max_points are s x s block means (ellipsoids.block_points): a
    # pixel lattice keeps or drops the receding flank's edge columns depending on where the
    # grid falls; the block means give every pixel's fit for any image position.
    from woz_console.perception.ellipsoids import block_points
    from woz_console.perception.nisa_features import facing_normal, trunk_yaw_deg

    up = np.array([0.0, -1.0, 0.0])

    def yaw(pts, counts=None):
        f = fit_ellipsoid(pts, part="lower_trunk", up_cam=up, counts=counts)
        return trunk_yaw_deg(facing_normal(f, up)[0], f.center_m, up)

    lattice_dev = []
    for dx in np.arange(0.0, 0.012, 0.002):  # sub-block shifts across the image (s = 4 here)
        e = trunk((dx, 0.2, 1.5), 12.0, radii=(0.2, 0.155, 0.78 * 0.155))
        depth, lab = render([(3, e, "cylinder")])
        every, mask = part_points(depth, lab, 3, INTR, max_points=10 ** 6)
        assert len(every) > 10000
        pts, counts = block_points(depth, mask, (0, 0), INTR, 1500)
        assert len(pts) <= 1500 * 1.2 and counts.sum() == len(every)
        assert yaw(pts, counts) == pytest.approx(yaw(every), abs=0.2)
        lattice, _ = part_points(depth, lab, 3, INTR, max_points=1500)
        lattice_dev.append(abs(yaw(lattice) - yaw(every)))
    assert max(lattice_dev) > 1.0  # guard: the lattice alone does move the yaw
    # a crop's offset does not change the blocks (they tile the image, not the crop)
    y0, x0 = np.nonzero(mask)[0].min() - 3, np.nonzero(mask)[1].min() - 5
    crop_pts, crop_counts = block_points(depth[y0:, x0:], mask[y0:, x0:], (x0, y0), INTR, 1500)
    assert np.allclose(crop_pts, pts) and np.array_equal(crop_counts, counts)


def test_block_means_carry_a_share_of_the_depth_noise():
    # A block mean of n pixels has 1/n of a pixel's noise variance: the fit subtracts that, so a
    # noisy trunk's depth extent is the same from block means as from every pixel.
    from woz_console.perception.ellipsoids import block_points

    rng = np.random.default_rng(5)
    e = trunk((0.0, 0.1, 2.0), 10.0, radii=(0.2, 0.17, 0.12))
    depth, lab = render([(2, e, "cylinder")])
    depth = kinect_noise(depth, rng, sigma_at_1m=0.004)
    every, mask = part_points(depth, lab, 2, INTR, max_points=10 ** 6)
    noise = depth_noise_var(depth, mask)
    f_all = fit_ellipsoid(every, noise_var_m2=noise, part="upper_trunk")
    pts, counts = block_points(depth, mask, (0, 0), INTR, 1500)
    f_blk = fit_ellipsoid(pts, noise_var_m2=noise, part="upper_trunk", counts=counts)
    assert f_blk.radii_m == pytest.approx(f_all.radii_m, abs=0.01)
    # guard: taken as pixels (a whole pixel's noise subtracted from each block mean) they read
    # the trunk >1 cm too shallow
    f_raw = fit_ellipsoid(pts, noise_var_m2=noise, part="upper_trunk")
    assert f_all.radii_m[2] - f_raw.radii_m[2] > 0.01


@pytest.mark.parametrize("yaw", [0.0, 10.0])
def test_lower_trunk_with_hidden_flanks_keeps_its_centre(yaw):
    # Hands clasped in front of the belly: forearms from the elbows beside the lower trunk's
    # top down to the hands below its middle hide both flanks on most rows, leaving the middle
    # of its front. Its lateral spread then under-reads the breadth (so the anthropometric
    # depth) and the visible mean is the front's nearest part: the cap moments put the centre
    # too near (a lean read as "back"). With the widest rows' measured width and each point's
    # own front-surface depth (EllipsoidConfig.hidden_flank_share) it stays within ~1.5 cm.
    from woz_console.perception.ellipsoids import EllipsoidConfig
    from woz_console.perception.part_points import _PartCrop, hidden_flank_breadth

    rng = np.random.default_rng(int(yaw) + 3)
    z = 2.0
    lt = trunk((0.0, 0.26, z), yaw, radii=(0.1, 0.155, 0.78 * 0.155))
    arms = []
    for s in (-1.0, 1.0):
        elbow, hand = np.array([s * 0.21, 0.12]), np.array([s * 0.02, 0.44])
        d = np.r_[hand - elbow, 0.0]
        length = float(np.linalg.norm(d))
        d /= length
        R = np.stack([d, np.array([0.0, 0.0, 1.0]), np.cross(d, [0.0, 0.0, 1.0])], 1)
        arms.append(Ellipsoid(np.r_[0.5 * (elbow + hand), z - 0.17], np.array([0.5 * length, 0.04, 0.04]), R))
    depth, lab = render([(3, lt, "cylinder"), (6, arms[0]), (7, arms[1])])
    depth = kinect_noise(depth, rng)
    # below the forearms the segmentation reads the lower body (hips and thighs), as on a person
    # (the hips' line runs under the hands): no trunk pixels enclose the forearms there
    under = np.maximum.accumulate(np.isin(lab, (6, 7)), axis=0) & (lab == 3)
    lab = np.where(under, 8, lab).astype(np.uint8)
    up = np.array([0.0, -1.0, 0.0])
    crop = _PartCrop.of(depth, lab, 3, (4, 5, 6, 7))
    share, hb = hidden_flank_breadth(crop, lab, (4, 5, 6, 7), depth, INTR.fx)
    assert share > 0.6
    # the widest visible rows (above the forearms): the projected half-breadth, 0.155 at yaw 0
    assert hb == pytest.approx(0.155 * np.cos(np.radians(yaw)), abs=0.012)
    errs = []
    for share_cfg in (0.5, None):
        fits, _ = fit_parts(depth, lab, INTR, config=EllipsoidConfig(hidden_flank_share=share_cfg), up_cam=up)
        errs.append(float(fits["lower_trunk"].center_m[2] - lt.center_m[2]))
    # measured: -0.7 / -0.9 cm with it, -4.0 / -4.0 cm (too near) without
    assert abs(errs[0]) < 0.015
    assert errs[1] < -0.025  # guard: the cap moments alone do put it too near


def test_hidden_flank_breadth_counts_only_arms_in_front():
    # An arm hanging beside the lower trunk but well behind its edge hides nothing.
    from woz_console.perception.part_points import _PartCrop, hidden_flank_breadth

    z = 2.0
    lt = trunk((0.0, 0.3, z), 0.0, radii=(0.14, 0.155, 0.78 * 0.155))
    R = np.stack([np.array([0, -1.0, 0]), np.array([1.0, 0, 0]), np.array([0, 0, 1.0])], 1)
    behind = [Ellipsoid(np.array([s * 0.19, 0.3, z + 0.12]), np.array([0.2, 0.04, 0.04]), R) for s in (-1.0, 1.0)]
    depth, lab = render([(3, lt, "cylinder"), (6, behind[0]), (7, behind[1])])
    crop = _PartCrop.of(depth, lab, 3, (4, 5, 6, 7))
    share, hb = hidden_flank_breadth(crop, lab, (4, 5, 6, 7), depth, INTR.fx)
    assert share < 0.1
    assert hb == pytest.approx(0.155, abs=0.01)
    share_all, _ = hidden_flank_breadth(crop, lab, (4, 5, 6, 7), depth, INTR.fx, behind_m=None)
    assert share_all > 0.9  # guard: the arms do touch the trunk's contour in the image


@pytest.mark.parametrize("yaw", [8.0, 14.0])
def test_middle_of_a_turned_section_with_its_measured_breadth_keeps_yaw_and_centre(yaw):
    # Only the middle half of a turned lower trunk's front is visible (its flanks hidden). The
    # moments of the middle alone read a narrow section (its depth slope then means a larger
    # turn, and its centre sits too near); given the section's measured half-breadth
    # (fit_ellipsoid's section_half_breadth_m) the fit is a section of that breadth.
    from woz_console.perception.nisa_features import facing_normal, trunk_yaw_deg

    up, e, depth, lab = _noisy_cylinder_trunk((0.0, 0.2, 2.0), yaw, (0.1, 0.155, 0.78 * 0.155))
    cols = np.nonzero((lab == 3).any(axis=0))[0]
    c_mid, half_px = 0.5 * (cols[0] + cols[-1]), 0.5 * (cols[-1] - cols[0] + 1)
    u = np.arange(lab.shape[1])
    lab[:, np.abs(u - c_mid) > 0.5 * half_px] = 0  # the middle half of the projected width
    pts, mask = part_points(depth, lab, 3, INTR, max_points=100000)
    half_breadth_m = half_px * 2.0 / INTR.fx  # the projected half-breadth at 2 m
    got = {}
    for hb in (half_breadth_m, None):
        f = fit_ellipsoid(pts, noise_var_m2=depth_noise_var(depth, mask), part="lower_trunk", up_cam=up,
                          section_half_breadth_m=hb)
        got[hb] = (abs(trunk_yaw_deg(facing_normal(f, up)[0], f.center_m, up)), float(f.center_m[2] - e.center_m[2]))
    with_hb, without = got[half_breadth_m], got[None]
    # measured (yaw deg, centre depth error m): 8 deg -> (7.3, -0.001) with, (6.8, -0.072) without;
    # 14 deg -> (13.5, -0.000) with, (12.6, -0.072) without
    assert abs(with_hb[0] - yaw) < 1.5
    assert abs(with_hb[0] - yaw) < abs(without[0] - yaw)
    assert abs(with_hb[1]) < 0.015
    assert without[1] < -0.03  # guard: the middle's own moments put the centre too near
