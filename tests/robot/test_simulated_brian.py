"""The simulated Brian visibly performs each gesture, shows expressions, and reports completion."""

import math

import pytest

from woz_console.robot import RobotReport, SimulatedBrian, Speaker
from woz_console.robot.brian_model import FACES, solve_arm, ArmTarget
from woz_console.stages import GESTURES, Behaviour


class Clock:
    def __init__(self):
        self.t = 50.0

    def __call__(self):
        return self.t


def _brian():
    clock = Clock()
    brian = SimulatedBrian(clock=clock, speaker=Speaker())
    reports = []
    brian.add_listener(reports.append)
    return brian, clock, reports


def _b(gesture="none", expression="neutral", duration_s=3.0, speech="Hello there."):
    return Behaviour(id=f"test_{gesture}", label=gesture, speech=speech, gesture=gesture,
                     expression=expression, duration_s=duration_s)


def _dist(a, b):
    return math.dist(a, b)


def _settled(brian, clock, behaviour, dt=1.0):
    brian.perform(behaviour, behaviour.speech)
    clock.t += dt
    return brian.pose_at(clock.t)


def test_rest_pose_hands_hang_at_the_sides():
    brian, clock, _ = _brian()
    pose = brian.pose_at(clock.t)
    assert pose.left_hand_m[1] > 0.15 and pose.right_hand_m[1] < -0.15  # y = Brian's left
    assert pose.left_hand_m[2] < 1.0 and pose.right_hand_m[2] < 1.0
    names = {s.name for s in pose.segments}
    assert {"upper_trunk", "lower_trunk", "left_upper_arm", "left_lower_arm",
            "right_upper_arm", "right_lower_arm"} <= names


def test_segments_keep_their_lengths_in_every_gesture():
    brian, clock, _ = _brian()
    for gesture in GESTURES:
        pose = _settled(brian, clock, _b(gesture), dt=0.7)
        for side in ("left", "right"):
            upper, lower = pose.segment(f"{side}_upper_arm"), pose.segment(f"{side}_lower_arm")
            assert _dist(upper.start_m, upper.end_m) == pytest.approx(brian.dims.upper_arm_m, abs=1e-6)
            assert _dist(lower.start_m, lower.end_m) == pytest.approx(brian.dims.lower_arm_m, abs=1e-6)
            assert upper.end_m == lower.start_m  # connected at the elbow


def test_wave_oscillates_the_raised_forearm():
    brian, clock, _ = _brian()
    _settled(brian, clock, _b("wave"))
    ys, zs = [], []
    for i in range(20):
        clock.t += 0.05
        pose = brian.pose_at(clock.t)
        ys.append(pose.right_hand_m[1])
        zs.append(pose.right_hand_m[2])
    assert min(zs) > brian.dims.shoulder_z_m  # hand above the shoulder
    assert max(ys) - min(ys) > 0.1  # visibly swinging


def test_point_reaches_forward_towards_the_participant():
    brian, clock, _ = _brian()
    pose = _settled(brian, clock, _b("point"))
    assert pose.right_hand_m[0] > 0.45 and abs(pose.right_hand_m[2] - brian.dims.shoulder_z_m) < 0.1


def test_cross_arms_puts_each_hand_on_the_other_side():
    brian, clock, _ = _brian()
    pose = _settled(brian, clock, _b("cross_arms"))
    assert pose.right_hand_m[1] > 0.05 and pose.left_hand_m[1] < -0.05
    assert all(h[0] > brian.dims.trunk_radius_m for h in (pose.left_hand_m, pose.right_hand_m))


def test_hand_on_head():
    brian, clock, _ = _brian()
    pose = _settled(brian, clock, _b("hand_on_head"))
    head_top = (pose.head_center_m[0], pose.head_center_m[1], pose.head_center_m[2] + pose.head_radius_m)
    assert _dist(pose.right_hand_m, head_top) < 0.1


def test_nod_moves_the_head():
    brian, clock, _ = _brian()
    _settled(brian, clock, _b("nod"), dt=0.6)
    pitches = []
    for _ in range(20):
        clock.t += 0.05
        pitches.append(brian.pose_at(clock.t).head_pitch_rad)
    assert max(pitches) - min(pitches) > 0.2


def test_transitions_are_smooth_not_jumps():
    brian, clock, _ = _brian()
    before = brian.pose_at(clock.t).right_hand_m
    brian.perform(_b("point"), "")
    just_after = brian.pose_at(clock.t + 0.02).right_hand_m
    assert _dist(before, just_after) < 0.02


@pytest.mark.parametrize("expression", ["smile", "sad", "surprised"])
def test_expressions_change_the_face(expression):
    brian, clock, _ = _brian()
    pose = _settled(brian, clock, _b(expression=expression, speech=""))
    assert pose.face == FACES[expression] and pose.expression == expression
    if expression == "smile":
        assert pose.face.mouth_curve > 0.5
    if expression == "sad":
        assert pose.face.mouth_curve < -0.5 and pose.face.brow_tilt_deg > 0


def test_speech_bubble_and_talking_mouth_while_speaking():
    brian, clock, _ = _brian()
    pose = _settled(brian, clock, _b(speech="Please spell the word world."), dt=0.3)
    assert pose.speech_text == "Please spell the word world." and pose.speaking
    opens = {round(brian.pose_at(clock.t + k * 0.06).face.mouth_open, 2) for k in range(5)}
    assert len(opens) > 2


def test_done_after_duration_then_rest_but_crossed_arms_hold():
    brian, clock, reports = _brian()
    brian.perform(_b("wave", duration_s=3.0), "Hi")
    clock.t += 2.9
    brian.poll()
    assert reports == [] and brian.state().busy
    clock.t += 0.2
    brian.poll()
    assert reports == [RobotReport("done", "test_wave")]
    st = brian.state()
    assert not st.busy and st.gesture == "none" and st.speech_text == ""
    brian.perform(_b("cross_arms", duration_s=1.0), "")
    clock.t += 1.5
    brian.poll()
    assert brian.state().gesture == "cross_arms"  # the repetitive stage keeps its arms crossed


def test_stop_goes_to_neutral_rest_at_once_without_report():
    brian, clock, reports = _brian()
    brian.perform(_b("point", expression="sad"), "text")
    brian.stop()
    st = brian.state()
    assert (st.busy, st.gesture, st.expression, st.speech_text, st.speaking) == (False, "none", "neutral", "", False)
    clock.t += 10
    brian.poll()
    assert reports == []


def test_ik_clamps_unreachable_targets():
    elbow, hand = solve_arm((0.0, 0.0, 0.0), ArmTarget((5.0, 0.0, 0.0), (0.0, 0.0, -1.0)), 0.3, 0.3)
    assert hand[0] == pytest.approx(0.6, abs=1e-4) and _dist(elbow, (0, 0, 0)) == pytest.approx(0.3)
