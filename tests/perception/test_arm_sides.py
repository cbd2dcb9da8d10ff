"""arm_sides: each lower arm takes the side of the upper arm it joins on one surface (constructed label maps)."""

from dataclasses import replace

import numpy as np

from kinect_io.body import PartLabel as P
from woz_console.perception.arm_sides import assign_arm_sides, side_evidence
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.types import Box

CFG = SegmentationConfig()
PX_PER_M = 525.0 / 2.0  # a person at 2 m
BOX = Box(0, 0, 200, 200)


def _scene(forearm_l_under=P.RIGHT_UPPER_ARM, step_m=0.0):
    """Two upper arms (image left = the person's right) hanging to two forearms below them.

    forearm_l_under: the upper arm whose elbow the forearm LABELLED left hangs from (the
    person's left upper arm is image right: RIGHT_UPPER_ARM here means the label is wrong).
    step_m: how much nearer the camera both forearms lie than the upper arms (0: one surface).
    """
    lab = np.zeros((200, 200), np.uint8)
    depth = np.zeros((200, 200), np.float32)
    lab[40:100, 40:60] = P.RIGHT_UPPER_ARM  # image left
    lab[40:100, 140:160] = P.LEFT_UPPER_ARM  # image right
    lab[60:160, 80:120] = P.UPPER_TRUNK
    depth[lab > 0] = 2.0
    left_cols = slice(40, 60) if forearm_l_under == P.RIGHT_UPPER_ARM else slice(140, 160)
    right_cols = slice(140, 160) if forearm_l_under == P.RIGHT_UPPER_ARM else slice(40, 60)
    lab[100:150, left_cols] = P.LEFT_LOWER_ARM
    lab[100:150, right_cols] = P.RIGHT_LOWER_ARM
    depth[100:150, 40:60] = 2.0 - step_m
    depth[100:150, 140:160] = 2.0 - step_m
    return lab, depth


def test_forearms_on_the_wrong_sides_are_exchanged():
    lab, depth = _scene(P.RIGHT_UPPER_ARM)
    ev = side_evidence(lab, depth, PX_PER_M, CFG)
    # the contact is the elbow's 20 px across = 0.076 m of outline
    assert ev.swapped_m > 0.05 and ev.straight_m == 0.0
    out, notes = assign_arm_sides(lab, depth, BOX, PX_PER_M, CFG)
    assert notes and notes[0].startswith("sides:")
    assert (out[100:150, 40:60] == P.RIGHT_LOWER_ARM).all()
    assert (out[100:150, 140:160] == P.LEFT_LOWER_ARM).all()
    assert ((out == P.LEFT_LOWER_ARM).sum(), (out == P.RIGHT_LOWER_ARM).sum()) == (1000, 1000)
    keep = ~np.isin(lab, [P.LEFT_LOWER_ARM, P.RIGHT_LOWER_ARM])
    assert np.array_equal(out[keep], lab[keep])
    assert (lab[100:150, 40:60] == P.LEFT_LOWER_ARM).all()  # the input is not modified


def test_forearms_on_their_own_sides_are_kept():
    lab, depth = _scene(P.LEFT_UPPER_ARM)
    out, notes = assign_arm_sides(lab, depth, BOX, PX_PER_M, CFG)
    assert out is lab and notes == ()


def test_a_depth_step_is_no_attachment():
    # forearms 10 cm in front of the upper arms' ends (a hand resting on an arm, not its elbow)
    lab, depth = _scene(P.RIGHT_UPPER_ARM, step_m=0.10)
    ev = side_evidence(lab, depth, PX_PER_M, CFG)
    assert ev.swapped_m == 0.0 and ev.straight_m == 0.0
    out, notes = assign_arm_sides(lab, depth, BOX, PX_PER_M, CFG)
    assert out is lab and notes == ()


def test_a_tie_keeps_the_skin_only_answer():
    lab, depth = _scene(P.RIGHT_UPPER_ARM)
    # each forearm also touches its own side's upper arm as much as the other (stacked across)
    lab[150:152, 40:60] = P.LEFT_UPPER_ARM
    lab[150:152, 140:160] = P.RIGHT_UPPER_ARM
    depth[150:152, 40:60] = depth[150:152, 140:160] = 2.0
    ev = side_evidence(lab, depth, PX_PER_M, CFG)
    assert ev.swapped_m < CFG.trunks.side_margin_ratio * ev.straight_m
    out, notes = assign_arm_sides(lab, depth, BOX, PX_PER_M, CFG)
    assert out is lab and notes == ()


def test_an_upper_arm_hidden_keeps_the_skin_only_answer():
    lab, depth = _scene(P.RIGHT_UPPER_ARM)
    lab[lab == P.LEFT_UPPER_ARM] = P.UPPER_TRUNK
    assert side_evidence(lab, depth, PX_PER_M, CFG).reason == "an upper arm hidden"
    out, notes = assign_arm_sides(lab, depth, BOX, PX_PER_M, CFG)
    assert out is lab and notes == ()


def test_switched_off():
    lab, depth = _scene(P.RIGHT_UPPER_ARM)
    cfg = replace(CFG, trunks=replace(CFG.trunks, arm_sides=False))
    out, notes = assign_arm_sides(lab, depth, BOX, PX_PER_M, cfg)
    assert out is lab and notes == ()


def test_only_the_box_is_searched():
    lab, depth = _scene(P.RIGHT_UPPER_ARM)
    big = np.zeros((300, 400), np.uint8)
    bd = np.zeros((300, 400), np.float32)
    big[50:250, 100:300], bd[50:250, 100:300] = lab, depth
    out, notes = assign_arm_sides(big, bd, Box(100, 50, 300, 250), PX_PER_M, CFG)
    assert notes and (out[150:200, 140:160] == P.RIGHT_LOWER_ARM).all()


def _crossed_scene():
    """Forearms crossed in front, stacked across the body on one surface with the upper arms:
    the person's left one (image right elbow) on top, its hand past the other elbow against the
    RIGHT upper arm; the right one below, its hand against the LEFT upper arm. Labelled right
    by who holds each end, their own elbows hidden under each other / labelled trunk."""
    lab = np.zeros((200, 200), np.uint8)
    depth = np.zeros((200, 200), np.float32)
    lab[40:130, 30:50] = P.RIGHT_UPPER_ARM  # image left
    lab[40:130, 150:170] = P.LEFT_UPPER_ARM  # image right
    lab[40:160, 50:150] = P.UPPER_TRUNK
    lab[100:112, 50:135] = P.LEFT_LOWER_ARM  # its hand at the right upper arm
    lab[112:124, 65:150] = P.RIGHT_LOWER_ARM  # its hand at the left upper arm
    depth[lab > 0] = 2.0
    return lab, depth


def test_crossed_forearms_keep_the_sides_of_who_holds_each_end():
    # Each hand lies against the other side's upper arm, which the contacts read as the
    # forearms' own (they would be exchanged); stacked across the body they are crossed
    # forearms, sided by separation (SeparationConfig.two_arms_overlap_crossed).
    lab, depth = _crossed_scene()
    ev = side_evidence(lab, depth, PX_PER_M, CFG)
    assert ev.swapped_m > 0.03 and ev.straight_m == 0.0  # (the test can fail)
    off = replace(CFG, separation=replace(CFG.separation, two_arms_overlap_crossed=0.0))
    assert assign_arm_sides(lab, depth, BOX, PX_PER_M, off)[1]
    out, notes = assign_arm_sides(lab, depth, BOX, PX_PER_M, CFG)
    assert out is lab and notes == ()
