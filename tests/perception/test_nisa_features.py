"""NISA features [II-A, nisa_definitions.md] on constructed geometry: every class, margins, UNKNOWN."""

import numpy as np
import pytest

from kinect_io.body import Ellipsoid
from woz_console.perception.classification_config import ClassificationConfig
from woz_console.perception.arm_memory import ArmMemory, update_arm_memory, went_behind
from woz_console.perception.nisa_features import (arm_class, lean_from_centres, nisa_features,
                                                  orientation_from_yaw, trunk_orientation, trunk_yaw_deg)
from woz_console.perception.types import UNKNOWN, EllipsoidModel

UP = np.array([0.0, -1.0, 0.0])  # camera level: up is -y


def _rot_about(axis, deg):
    axis = axis / np.linalg.norm(axis)
    a = np.radians(deg)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


@pytest.mark.parametrize("yaw, cls", [(0.0, "T"), (2.5, "T"), (-2.9, "T"), (3.5, "N"), (-14.0, "N"),
                                      (16.0, "A"), (-60.0, "A"), (89.0, "A")])
@pytest.mark.parametrize("camera_pitch", [0.0, 12.0])
def test_trunk_yaw_about_gravity(yaw, cls, camera_pitch):
    # a camera pitched down by camera_pitch: gravity is no longer -y in camera coordinates
    R_cam_world = _rot_about(np.array([1.0, 0, 0]), camera_pitch)
    up = R_cam_world @ np.array([0.0, -1.0, 0.0])
    center = R_cam_world @ np.array([0.0, 0.0, 2.0])
    toward = -center / np.linalg.norm(center)
    normal = _rot_about(up, yaw) @ (toward - (toward @ up) * up)
    measured = trunk_yaw_deg(-normal if yaw % 2 else normal, center, up)  # sign of the normal is irrelevant
    assert measured == pytest.approx(yaw, abs=1e-6)
    f = orientation_from_yaw(measured)
    assert f.value == cls
    assert f.margin == pytest.approx(min(abs(abs(yaw) - 3), abs(abs(yaw) - 15)), abs=1e-6)


def test_positive_yaw_is_toward_the_persons_left():
    # The person's left is the image's right (+x). Turning the chest toward their left moves the
    # normal's horizontal direction from -z toward +x... seen from above (y down) that is a
    # rotation about up (-y) by +yaw.
    center = np.array([0.0, 0.0, 2.0])
    normal = np.array([np.sin(np.radians(20)), 0.0, -np.cos(np.radians(20))])
    assert trunk_yaw_deg(normal, center, UP) == pytest.approx(20.0)


def _trunk(center, yaw=0.0, radii=(0.22, 0.17, 0.12), estimated=False):
    R0 = np.stack([UP, np.array([1.0, 0, 0]), np.array([0, 0, -1.0])], 1)
    R = _rot_about(UP, yaw) @ R0
    return Ellipsoid(np.array(center, float), np.array(radii), R, estimated)


def test_trunk_orientation_unknown_when_round_or_estimated():
    assert trunk_orientation(_trunk([0, 0, 2], 20), UP, name="upper trunk").value == "A"
    f = trunk_orientation(_trunk([0, 0, 2], radii=(0.22, 0.15, 0.149)), UP, name="lower trunk")
    assert f.value == UNKNOWN and "round" in f.reason
    f = trunk_orientation(_trunk([0, 0, 2], estimated=True), UP, name="upper trunk")
    assert f.value == UNKNOWN and "estimated" in f.reason
    assert trunk_orientation(None, UP, name="upper trunk").value == UNKNOWN


HIP = np.array([0.0, 0.3, 2.0])


def _shoulder(pitch_deg=0.0, roll_deg=0.0, length=0.5):
    # forward = toward the camera = -z; the person's left = +x (they face the camera)
    return HIP + length * np.array([np.tan(np.radians(roll_deg)), -1.0, -np.tan(np.radians(pitch_deg))])


@pytest.mark.parametrize("pitch, roll, cls", [
    (0, 0, "upright"), (3, -3, "upright"), (12, 0, "forward"), (-10, 2, "back"),
    (0, 11, "left"), (1, -9, "right"), (15, 9, "forward"), (6, 0, "upright"), (7.2, 0, "forward")])
def test_lean_cases(pitch, roll, cls):
    f = lean_from_centres(_shoulder(pitch, roll), HIP, UP)
    assert f.value == cls
    big = max(abs(pitch), abs(roll))
    assert f.margin is not None and f.margin <= abs(big - 6.5) + 1e-6
    if 5 < big < 8:
        assert "nearer class" in f.reason and f.margin < 1.6


def test_lean_unknown_when_upside_down():
    assert lean_from_centres(HIP + np.array([0, 0.5, 0]), HIP, UP).value == UNKNOWN


def _forearm(forward_m, n=9):
    """Points along a forearm axis (elbow -> hand) at a constant forward coordinate."""
    pts = np.zeros((n, 3))
    pts[:, 0] = np.linspace(-0.1, 0.1, n)
    pts[:, 1] = np.linspace(-0.2, 0.0, n)
    pts[:, 2] = forward_m
    return pts


def test_arm_classes_in_trunk_frame():
    front, back = 0.12, 0.12
    t = arm_class(_forearm(0.20), front, back)  # crossed in front of the chest
    assert t.value == "T" and t.margin == pytest.approx(0.20 - 0.12 - 0.02, abs=0.01)
    n = arm_class(_forearm(0.02), front, back)  # at the side
    assert n.value == "N" and n.margin > 0.05
    a = arm_class(_forearm(-0.18), front, back)  # behind the back
    assert a.value == "A" and a.margin == pytest.approx(0.06, abs=0.01)
    edge = arm_class(_forearm(0.135), front, back)  # 1.5 cm in front: not "a couple of cm"
    assert edge.value == "N" and edge.margin < 0.01
    u = arm_class(np.zeros((0, 3)), front, back)
    assert u.value == UNKNOWN
    # hand behind the back but the elbow at the side: A is judged on the hand points
    pts = _forearm(0.0)
    pts[-3:, 2] = -0.15
    assert arm_class(pts, front, back, hand_points_in_trunk_frame=pts[-3:]).value == "A"


def test_arm_memory_going_behind():
    mem = ArmMemory()
    for i, rel in enumerate([0.0, 0.01, 0.03, 0.06]):
        mem = update_arm_memory(mem, "left", rel, 10.0 + 0.1 * i)
    mem = update_arm_memory(mem, "left", None, 11.0)
    assert went_behind(mem.left, 12.0)
    assert not went_behind(mem.left, 40.0)  # too long ago
    still = ArmMemory()
    for i in range(5):
        still = update_arm_memory(still, "right", 0.04, 10.0 + 0.1 * i)
    assert not went_behind(still.right, 11.0)  # at the side, not moving back
    held = ArmMemory()
    for i in range(5):  # a hand held behind the back, peeking out: not moving, but behind the body
        held = update_arm_memory(held, "left", 0.26, 10.0 + 0.4 * i)
    assert went_behind(held.left, 12.5)
    side = ArmMemory()
    for i in range(5):
        side = update_arm_memory(side, "left", 0.10, 10.0 + 0.4 * i)
    assert not went_behind(side.left, 12.5)  # hanging at the side (~ trunk centre depth)


def test_features_from_model_with_hidden_arm():
    ut = _trunk([0.0, -0.05, 2.0], 0.0)
    lt = _trunk([0.0, 0.3, 2.0], 0.0, radii=(0.13, 0.16, 0.11))
    # the left forearm across the chest, 20 cm in front of the trunk centre (camera -z)
    left = Ellipsoid(np.array([0.0, -0.05, 1.8]), np.array([0.12, 0.035, 0.035]), np.eye(3))
    hidden = Ellipsoid(np.array([-0.25, 0.2, 2.1]), np.array([0.12, 0.035, 0.035]), np.eye(3)[:, [1, 0, 2]] * [1, 1, -1],
                       estimated=True)
    model = EllipsoidModel(parts={"upper_trunk": ut, "lower_trunk": lt, "left_lower_arm": left,
                                  "right_lower_arm": hidden})
    mem = ArmMemory()
    for i, rel in enumerate([0.0, 0.04, 0.08]):
        mem = update_arm_memory(mem, "right", rel, 1.0 + 0.1 * i)
    f = nisa_features(model, up_cam=UP, arm_memory=mem, t_s=6.0)
    assert f.upper_trunk.value == "T" and f.lower_trunk.value == "T" and f.lean.value == "upright"
    assert f.arm_left.value == "T" and f.arm_right.value == "A" and "behind" in f.arm_right.reason
    assert f.arms.value == "T"
    f2 = nisa_features(EllipsoidModel(parts={"upper_trunk": ut, "lower_trunk": lt}), up_cam=UP, t_s=6.0)
    assert f2.arm_left.value == UNKNOWN and f2.arms.value == UNKNOWN
    # the chest's front surface measured from visible points moves the threshold
    chest = np.column_stack([np.zeros(50), np.linspace(-0.1, 0.0, 50), np.full(50, 2.0 - 0.19)])
    f3 = nisa_features(model, up_cam=UP, upper_trunk_points_cam=chest, arm_memory=mem, t_s=6.0)
    assert f3.arm_left.value == "N"  # the forearm is 20 cm in front of the centre, only 1 cm in front of this chest


def test_hidden_forearm_is_judged_by_its_visible_surface():
    # A forearm mostly hidden behind the other arm fits a short stub whose axis ends lie where
    # it disappears (at the chest's front here); its visible surface, 8 cm further forward,
    # says it is in front of the chest (T). An arm at the side stays N either way.
    from woz_console.perception.nisa_features import lower_arm_surface_axis

    front, back, radius = 0.12, 0.12, 0.025
    stub = _forearm(0.12)
    surface = _forearm(0.12 + 0.08 + radius, n=40)
    extra = lower_arm_surface_axis(surface, radius, 95.0)
    assert extra is not None and extra[0, 2] == pytest.approx(0.20, abs=1e-6)
    assert arm_class(stub, front, back).value == "N"
    t = arm_class(np.vstack([stub, extra]), front, back)
    assert t.value == "T" and t.margin == pytest.approx(0.06, abs=0.01)
    side = _forearm(0.02)
    side_surface = _forearm(0.02 + radius, n=40)
    assert arm_class(np.vstack([side, lower_arm_surface_axis(side_surface, radius, 95.0)]), front, back).value == "N"
    assert lower_arm_surface_axis(np.zeros((3, 3)), radius, 95.0) is None  # too few points


def test_trunk_frame_up_is_the_lean_axis_not_a_round_section_axis():
    # A squat upper trunk whose frontal section is nearly round: its axis nearest the vertical
    # may be tilted far off; the frame's up follows the given trunk axis and forward stays the
    # horizontal facing normal.
    from kinect_io.body import Ellipsoid
    from woz_console.perception.nisa_features import trunk_frame

    a = np.radians(35.0)
    tilt = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    R = tilt @ np.stack([np.array([0, -1.0, 0]), np.array([1.0, 0, 0]), np.array([0, 0, 1.0])], 1)
    e = Ellipsoid(np.array([0.0, 0.0, 2.0]), np.array([0.18, 0.17, 0.12]), R)
    up = np.array([0.0, -1.0, 0.0])
    fr = trunk_frame(e, up, trunk_axis_cam=up)
    assert np.allclose(fr.R_cam_trunk[:, 1], up)
    assert abs(fr.R_cam_trunk[:, 2] @ up) < 1e-9  # forward horizontal
    tilted = trunk_frame(e, up)  # the ellipsoid's own axis: tilted with it
    assert abs(tilted.R_cam_trunk[:, 2] @ up) > 0.3


def _features(yaw_u, yaw_l, arm_l, arm_r="N"):
    from woz_console.perception.nisa_features import combined_arms
    from woz_console.perception.types import Feature, NisaFeatures

    left, right = Feature(arm_l, measure_m=0.05), Feature(arm_r, measure_m=0.0)
    up = orientation_from_yaw(yaw_u) if yaw_u is not None else Feature(UNKNOWN, reason="round")
    return NisaFeatures(upper_trunk=up, lower_trunk=orientation_from_yaw(yaw_l),
                        lean=Feature("upright", measure_deg=0.0), arm_left=left, arm_right=right,
                        arms=combined_arms(left, right))


def test_combine_fits_median_yaw_median_lean_axis_and_arm_vote():
    from woz_console.perception.nisa_features import combine_fits

    def model(lean_fwd_m):
        # upper trunk 0.35 m above the lower, its centre lean_fwd_m nearer the camera (forward)
        return EllipsoidModel(parts={"upper_trunk": _trunk([0.0, -0.05, 2.0 - lean_fwd_m], 0.0),
                                     "lower_trunk": _trunk([0.0, 0.3, 2.0], 0.0)})

    # three frames of one hold: the detection frame (last) alone would read the upper trunk N
    # (3.4 deg), a forward lean (one mis-measured centre) and the left arm N
    fits = [(_features(2.0, 1.0, "T"), model(0.0)), (_features(2.6, 4.0, "T"), model(0.01)),
            (_features(3.4, 2.0, "N"), model(0.2))]
    f = combine_fits(fits, up_cam=UP)
    assert f.upper_trunk.value == "T" and f.upper_trunk.measure_deg == pytest.approx(2.6)
    assert f.lower_trunk.value == "T" and f.lower_trunk.measure_deg == pytest.approx(2.0)
    assert f.lean.value == "upright"  # median axis: 1 cm forward over 0.35 m
    assert lean_from_centres(fits[-1][1].parts["upper_trunk"].center_m,
                             fits[-1][1].parts["lower_trunk"].center_m, UP).value == "forward"  # guard
    assert f.arm_left.value == "T" and f.arms.value == "T"
    # one fit: itself; a feature known on fewer than half the fits: the detection frame's
    assert combine_fits(fits[-1:], up_cam=UP) is fits[-1][0]
    few = [(_features(None, 1.0, "N"), model(0.0)), (_features(None, 1.0, "N"), model(0.0)),
           (_features(9.0, 1.0, "N"), model(0.0))]
    assert combine_fits(few, up_cam=UP).upper_trunk.measure_deg == pytest.approx(9.0)
    # an arm tie: the detection frame's class
    tie = [(_features(0.0, 0.0, "T"), model(0.0)), (_features(0.0, 0.0, "N"), model(0.0))]
    assert combine_fits(tie, up_cam=UP).arm_left.value == "N"


def _forearm_points(center, n=40, half_len=0.12):
    """Visible surface points of a horizontal forearm (camera frame) centred at `center`."""
    x = np.linspace(-half_len, half_len, n)
    return np.column_stack([center[0] + x, np.full(n, center[1]), np.full(n, center[2])])


def _model_with_right_arm_hidden():
    ut = _trunk([0.0, -0.05, 2.0], 0.0)
    lt = _trunk([0.0, 0.3, 2.0], 0.0, radii=(0.13, 0.16, 0.11))
    left = Ellipsoid(np.array([0.25, 0.2, 2.0]), np.array([0.12, 0.035, 0.035]), np.eye(3)[:, [1, 0, 2]])
    hidden = Ellipsoid(np.array([-0.25, 0.2, 2.1]), np.array([0.12, 0.035, 0.035]), np.eye(3)[:, [1, 0, 2]],
                       estimated=True)
    return EllipsoidModel(parts={"upper_trunk": ut, "lower_trunk": lt, "left_lower_arm": left,
                                 "right_lower_arm": hidden})


@pytest.mark.parametrize("surface_z, cls", [(1.80, "T"),  # a forearm across the chest, hidden behind the other
                                            (1.95, "N")])  # beside the chest (its surface 3 cm in front of the centre)
def test_a_hidden_arm_is_measured_where_it_was_last_seen_in_the_hold(surface_z, cls):
    model = _model_with_right_arm_hidden()
    mem = ArmMemory()
    # seen on two frames of the hold (it began at t=5.0), not moving back: not "gone behind"
    for t in (5.5, 5.6):
        mem = update_arm_memory(mem, "right", -0.15 if cls == "T" else -0.02, t,
                                points_cam_m=_forearm_points([-0.05, 0.0, surface_z]))
    f = nisa_features(model, up_cam=UP, arm_memory=mem, t_s=8.0, hold_start_t_s=5.0)
    assert f.arm_right.value == cls and "last seen in this hold" in f.arm_right.reason
    # the surface 20 cm in front of the trunk's centre: its axis 16.5 cm, the chest 12 cm
    if cls == "T":
        assert f.arm_right.measure_m == pytest.approx(0.045, abs=0.005)
    # without the hold's start (or seen only before it began) the arm stays unknown
    assert nisa_features(model, up_cam=UP, arm_memory=mem, t_s=8.0).arm_right.value == UNKNOWN
    late = nisa_features(model, up_cam=UP, arm_memory=mem, t_s=8.0, hold_start_t_s=6.0)
    assert late.arm_right.value == UNKNOWN and "not visible" in late.arm_right.reason
    # a sighting just before the hold began (the movement's end, within sighting_before_hold_s) counts
    assert nisa_features(model, up_cam=UP, arm_memory=mem, t_s=8.0, hold_start_t_s=5.75).arm_right.value == cls


def test_an_arm_gone_behind_the_body_stays_A_before_its_sightings():
    model = _model_with_right_arm_hidden()
    mem = ArmMemory()
    for i, rel in enumerate([0.0, 0.04, 0.08]):  # moving back past the trunk's surface
        mem = update_arm_memory(mem, "right", rel, 5.0 + 0.1 * i,
                                points_cam_m=_forearm_points([-0.25, 0.2, 2.0 + rel]))
    f = nisa_features(model, up_cam=UP, arm_memory=mem, t_s=8.0, hold_start_t_s=5.0)
    assert f.arm_right.value == "A" and "going behind" in f.arm_right.reason
    # too few points in the sighting: nothing to measure
    few = update_arm_memory(ArmMemory(), "right", -0.15, 5.5, points_cam_m=_forearm_points([-0.05, 0.0, 1.8], n=4))
    g = nisa_features(model, up_cam=UP, arm_memory=few, t_s=8.0, hold_start_t_s=5.0)
    assert g.arm_right.value == UNKNOWN


def test_going_behind_is_judged_on_the_arms_own_track_not_a_region_that_took_its_label():
    mem = ArmMemory()
    t = 10.0
    for rel in (0.09, 0.10, 0.11, 0.13, 0.15, 0.17):  # the forearm going behind the back
        mem = update_arm_memory(mem, "left", rel, t)
        t += 1 / 30
    took = mem
    for rel in (-0.02, -0.02, -0.04):  # then 3 frames of another region (the other arm) labelled left
        took = update_arm_memory(took, "left", rel, t)
        t += 1 / 30
    assert went_behind(mem.left, 12.0) and went_behind(took.left, 12.0)
    # moving forward at a hand's speed is the arm itself: not behind
    fwd = mem
    for rel in (0.12, 0.07, 0.02, -0.03):
        fwd = update_arm_memory(fwd, "left", rel, t)
        t += 1 / 30
    assert not went_behind(fwd.left, 12.0)
    # a jump to a longer track than the one before it: that track is the arm
    short = ArmMemory()
    for k, rel in enumerate((0.10, 0.17, -0.02, -0.02, -0.03)):
        short = update_arm_memory(short, "left", rel, 10.0 + k / 30)
    assert not went_behind(short.left, 12.0)


def test_a_blip_after_the_arm_vanished_behind_the_back_is_not_the_arm():
    mem = ArmMemory()
    t = 10.0
    for rel in (0.06, 0.08, 0.11, 0.13, 0.15):  # the forearm going behind the back, then gone
        mem = update_arm_memory(mem, "left", rel, t)
        t += 1 / 30
    t += 0.3
    blip = mem
    for rel in (-0.056, -0.036):  # 2 frames of the other forearm's piece labelled left
        blip = update_arm_memory(blip, "left", rel, t)
        t += 1 / 30
    assert went_behind(blip.left, 12.0)
    assert not went_behind(blip.left, 12.0, ClassificationConfig(sighting_blip_s=0.0))
    # seen again for longer than a blip: the arm came back
    back = blip
    for rel in (-0.04,) * 8:
        back = update_arm_memory(back, "left", rel, t)
        t += 1 / 30
    assert not went_behind(back.left, 12.0)


def test_a_one_frame_blip_in_front_after_a_short_gap_is_not_the_arm():
    # tuning seed 12 hold 20 (hand on head, the other hand behind the back): the left forearm
    # rising 0.09 -> 0.16 m behind the trunk's surface, unseen 0.13 s, one frame of another region
    # labelled left 4 cm in front of it, then never seen in the 4 s hold
    mem = ArmMemory()
    t = 144.77
    for rel in (0.090, 0.092, 0.080, 0.082, 0.102, 0.105, 0.127, 0.131, 0.135, 0.139, 0.163):
        mem = update_arm_memory(mem, "left", rel, t)
        t += 1 / 30
    t += 3 / 30
    blip = update_arm_memory(mem, "left", -0.041, t)
    assert went_behind(blip.left, t + 1.2)
    assert not went_behind(blip.left, t + 1.2, ClassificationConfig(sighting_blip_gap_s=1.0))
    # the same gap followed by sightings still behind the surface: the arm's own track, not a blip
    cont = update_arm_memory(mem, "left", 0.12, t)
    assert went_behind(cont.left, t + 1.2)  # (its own track ends behind the trunk)
    fwd = mem
    for rel in (0.05, 0.0, -0.03):  # coming forward past the surface over more frames than the gap
        fwd = update_arm_memory(fwd, "left", rel, t)
        t += 2 / 30
    assert not went_behind(fwd.left, t + 1.2)


def test_a_hand_seen_behind_the_back_is_A_despite_a_few_mixed_pixels():
    # tuning seed 19 hold 1 (both hands behind the back, 1.5 m): the sighting's points 4-6 cm
    # behind the back surface, one of ~40 (a mixed pixel at the flank) in front of it
    model = _model_with_right_arm_hidden()  # upper trunk centre z = 2.0, half depth 0.12
    pts = _forearm_points([-0.05, 0.25, 2.0 + 0.12 + 0.035 + 0.05], n=39)
    pts[7, 2] = 2.0 - 0.02  # the mixed pixel
    mem = update_arm_memory(ArmMemory(), "right", 0.1, 5.5, points_cam_m=pts)
    f = nisa_features(model, up_cam=UP, arm_memory=mem, t_s=8.0, hold_start_t_s=5.0)
    assert f.arm_right.value == "A" and "last seen in this hold" in f.arm_right.reason
    # beside the trunk (its surface at the trunk's centre plane): N
    side = update_arm_memory(ArmMemory(), "right", 0.1, 5.5, points_cam_m=_forearm_points([-0.25, 0.25, 2.0], n=39))
    assert nisa_features(model, up_cam=UP, arm_memory=side, t_s=8.0, hold_start_t_s=5.0).arm_right.value == "N"


@pytest.mark.parametrize("gap_s, behind", [(0.2, True), (0.0, False)])
def test_an_arm_behind_the_back_stays_A_while_another_region_flickers_into_its_label(gap_s, behind):
    # tuning seed 17 hold 32 (hands behind the back, leaning forward, 1.7 m): the forearm going
    # behind the back and gone at 232.1 s; from 233.8 s the head labelled that lower arm on
    # single frames 0.2-0.6 s apart, 3 cm behind the trunk's median depth
    mem, t = ArmMemory(), 231.5
    for rel in (0.06, 0.07, 0.08, 0.09, 0.10, 0.11, 0.12, 0.13, 0.14, 0.14):
        mem = update_arm_memory(mem, "left", rel, t, gap_s=gap_s)
        t += 1 / 30
    for t in (233.83, 234.07, 234.40, 234.60, 235.60, 236.17):
        mem = update_arm_memory(mem, "left", 0.028, t, gap_s=gap_s)
        assert went_behind(mem.left, t + 0.4) == behind
    if gap_s:  # the memory keeps the track's last second of visibility, and nothing older than max_age_s
        assert len(mem.left) == 16
        late = update_arm_memory(mem, "left", 0.028, 243.0, gap_s=gap_s, max_age_s=10.0)
        assert [s.t_s for s in late.left][0] > 233.0
    # a continuously seen arm keeps the last second either way
    cont = ArmMemory()
    for i in range(60):
        cont = update_arm_memory(cont, "right", 0.1, 10.0 + i / 30, gap_s=gap_s)
    assert len(cont.right) == 31


def test_a_region_that_takes_the_label_in_pieces_is_not_the_arm():
    # tuning seed 11 hold 8 (hand on head, the other behind the back, 1.5 m): the right forearm
    # 0.17 -> 0.26 m behind the trunk's surface, then the raised left forearm labelled right in
    # 5 runs of 0-0.17 s, the first 0.28 m in front of it 0.07 s later
    mem = ArmMemory()
    for i, rel in enumerate((0.172, 0.184, 0.198, 0.217, 0.223, 0.242, 0.242, 0.256)):
        mem = update_arm_memory(mem, "right", rel, 57.97 + i / 30, gap_s=0.2)
    pieces = ((58.27, -0.027), (58.30, -0.195), (58.33, -0.150), (58.50, -0.130), (58.53, -0.05), (58.57, -0.046),
              (58.63, -0.130), (58.67, -0.051), (58.80, -0.057), (58.97, -0.126), (59.63, -0.052))
    took = mem
    for t, rel in pieces:
        took = update_arm_memory(took, "right", rel, t, gap_s=0.2)
    assert went_behind(took.right, 59.83)
    # one run of the same sightings, seen without a break: a track of its own (the arm came forward)
    one = mem
    for i, (_, rel) in enumerate(pieces):
        one = update_arm_memory(one, "right", rel, 58.27 + i / 30, gap_s=0.2)
    assert not went_behind(one.right, 59.83)


def test_blips_are_stripped_one_by_one():
    # the head labelled a lower arm on single frames now and then after the forearm went behind
    # the back (tuning seed 17 hold 32, whose track the memory then still holds)
    mem, t = ArmMemory(), 10.0
    for rel in (0.06, 0.08, 0.10, 0.12, 0.14):
        mem = update_arm_memory(mem, "left", rel, t)
        t += 1 / 30
    for t in (10.43, 10.68, 10.93):
        mem = update_arm_memory(mem, "left", 0.028, t)
    assert went_behind(mem.left, 11.5)


def test_a_hand_beside_the_hip_is_not_behind_the_back():
    # a hands-on-hips forearm with the elbow back (GT labels, tuning seed 13 hold 4 at 2.7 m): its
    # hand 6 mm behind the back surface's plane but 2.0 half breadths from the centre line
    front, back, half_breadth = 0.12, 0.12, 0.17
    forearm = np.column_stack([np.linspace(0.30, 0.345, 9), np.full(9, -0.25), np.linspace(-0.05, -0.15, 9)])
    hand = forearm[-3:]
    assert arm_class(forearm, front, back, hand_points_in_trunk_frame=hand).value == "A"
    f = arm_class(forearm, front, back, hand_points_in_trunk_frame=hand, half_breadth_m=half_breadth)
    assert f.value == "N" and f.margin > 0
    # behind the back within the trunk's breadth: A
    behind = forearm.copy()
    behind[:, 0] -= 0.2
    assert arm_class(behind, front, back, hand_points_in_trunk_frame=behind[-3:], half_breadth_m=half_breadth).value == "A"
