"""Static-pose timing [II-E] on constructed box sequences: hold length, jitter, jumps, dropouts."""

from dataclasses import replace

import numpy as np

from woz_console.perception.classification_config import StaticPoseConfig
from woz_console.perception.static_pose import (PartMeasure, StaticTrackerState, finish, measure_boxes, same_pose,
                                                sliver_ratio, update)
from woz_console.perception.types import Box

SIZE = (640, 480)
FPS = 30.0


def _boxes(dx=0, dy=0, drop=()):
    base = {"head": Box(300, 60, 340, 110), "upper_trunk": Box(270, 110, 370, 230),
            "lower_trunk": Box(275, 230, 365, 290), "left_lower_arm": Box(380, 200, 400, 280),
            "right_lower_arm": Box(240, 200, 260, 280), "left_upper_arm": None}
    out = {}
    for k, b in base.items():
        out[k] = None if (b is None or k in drop) else Box(b.x0 + dx, b.y0 + dy, b.x1 + dx, b.y1 + dy)
    return out


def _run(seq, config=StaticPoseConfig(), estimate_occluded_s=0.0):
    """seq: list of (t_s, boxes). Returns (detections, ends) as lists of StaticUpdate.
    estimate_occluded_s replaces the config's (0: these tests' rules without the estimate)."""
    config = replace(config, estimate_occluded_s=estimate_occluded_s)
    state = StaticTrackerState()
    detected, ended = [], []
    for t, boxes in seq:
        state, upd = update(state, boxes, t, image_size=SIZE, config=config)
        if upd.detected:
            detected.append(upd)
        if upd.ended:
            ended.append(upd)
    state, upd = finish(state)
    if upd.ended:
        ended.append(upd)
    return detected, ended


def _hold(t0, duration, **kw):
    n = int(round(duration * FPS))
    return [(t0 + i / FPS, _boxes(**kw)) for i in range(n + 1)]


def test_held_3_9_s_is_not_static():
    detected, ended = _run(_hold(10.0, 3.9) + _hold(14.0, 1.0, dx=80))
    assert detected == [] and ended == []


def test_held_4_1_s_is_one_static_pose_with_right_times():
    seq = _hold(10.0, 4.1) + _hold(14.2, 0.5, dx=80)
    detected, ended = _run(seq)
    assert len(detected) == 1 and len(ended) == 1
    d = detected[0]
    assert d.t_start == 10.0
    assert abs(d.t_detected - 14.0) <= 1.0 / FPS + 1e-9 and d.t_detected >= 14.0
    assert ended[0].t_end == 14.2  # the first frame out of tolerance
    assert ended[0].t_start == 10.0


def test_timing_uses_timestamps_not_frame_counts():
    # 5 fps for 4.2 s: 21 frames, far fewer than 4 s at 30 fps, still a static pose.
    seq = [(i * 0.2, _boxes()) for i in range(22)]
    detected, _ = _run(seq)
    assert len(detected) == 1 and detected[0].t_detected == 0.2 * 20


def test_jitter_inside_tolerance_is_held():
    rng = np.random.default_rng(3)
    # 2.5 % of 640 px = 16 px, of 480 px = 12 px: jitter the boxes by up to +-6 px.
    seq = [(i / FPS, _boxes(dx=int(rng.integers(-6, 7)), dy=int(rng.integers(-5, 6))))
           for i in range(int(6 * FPS))]
    detected, ended = _run(seq)
    assert len(detected) == 1 and len(ended) == 1
    assert ended[0].t_end == seq[-1][0]  # ended with the recording


def test_a_jump_ends_the_pose():
    seq = _hold(0.0, 5.0) + _hold(5.0 + 1 / FPS, 1.0, dx=20)  # 20 px > 16 px
    detected, ended = _run(seq)
    assert len(detected) == 1
    assert abs(ended[0].t_end - (5.0 + 1 / FPS)) < 1e-9


def test_short_dropout_is_forgiven_but_a_real_disappearance_is_not():
    # A 0.1 s dropout (3 frames, under max_glitch_s = 0.2 s) does not break the hold.
    seq = _hold(0.0, 2.0)
    seq += [(2.0 + k / FPS, _boxes(drop=("left_lower_arm",))) for k in (1, 2, 3)]
    seq += _hold(2.0 + 4 / FPS, 3.0)
    detected, ended = _run(seq)
    assert len(detected) == 1 and detected[0].t_start == 0.0

    seq = _hold(0.0, 4.5) + _hold(4.5 + 1 / FPS, 2.0, drop=("left_lower_arm",))
    detected, ended = _run(seq)
    assert len(detected) == 1
    assert abs(ended[0].t_end - (4.5 + 1 / FPS)) < 1e-9
    # the arm-less pose held for 2 s afterwards is not static
    assert len(ended) == 1


def test_missing_in_both_is_consistent_and_appearing_is_a_change():
    ref = {"head": PartMeasure(0.5, 0.2, 0.1, 0.1), "left_upper_arm": None}
    assert same_pose(ref, {"head": PartMeasure(0.51, 0.2, 0.1, 0.1), "left_upper_arm": None}, 0.025)
    assert not same_pose(ref, {"head": PartMeasure(0.5, 0.2, 0.1, 0.1),
                               "left_upper_arm": PartMeasure(0.6, 0.4, 0.05, 0.1)}, 0.025)


def test_no_phantom_during_slow_transition():
    # A 2 s transition moving 1 px per frame (never > 2.5 % between consecutive frames) between
    # two 1.5 s holds: nothing is held for 4 s, so no static pose.
    seq = _hold(0.0, 1.5)
    t = 1.5
    for i in range(60):
        t += 1 / FPS
        seq.append((t, _boxes(dx=i)))
    seq += _hold(t + 1 / FPS, 1.5, dx=60)
    detected, ended = _run(seq)
    assert detected == [] and ended == []


def test_no_person_never_holds():
    seq = [(i / FPS, None) for i in range(200)]
    detected, ended = _run(seq)
    assert detected == [] and ended == []


def test_a_flickering_speck_of_a_part_does_not_break_the_hold():
    # a hand peeking out from behind the back: a 6 x 8 px box that comes and goes every other frame
    seq = []
    for i in range(int(5 * FPS)):
        boxes = _boxes(drop=("left_lower_arm",))
        if i % 2:
            boxes["left_lower_arm"] = Box(390, 260, 396, 268)
        seq.append((i / FPS, boxes))
    detected, _ = _run(seq)
    assert len(detected) == 1 and detected[0].t_start == 0.0


def test_a_sliver_of_upper_arm_beside_the_trunk_does_not_break_the_hold():
    # 8 x 22 px of an upper arm (1.5 % of the upper trunk's box) shows for a second, then hides
    seq = []
    for i in range(int(5 * FPS)):
        boxes = _boxes()
        if 30 <= i < 60:
            boxes["left_upper_arm"] = Box(372, 150, 380, 172)
        seq.append((i / FPS, boxes))
    detected, _ = _run(seq)
    assert len(detected) == 1 and detected[0].t_start == 0.0


def test_lower_body_box_is_not_tracked():
    # The legs' box is cut by the image edge and the floor and changes while the person holds
    # still; only the seven model parts decide whether the pose is the same (paper II-E/II-F).
    seq = []
    for i in range(int(4.5 * FPS)):
        boxes = _boxes()
        widen = 40 if i >= 2 * FPS else 0  # the legs' box grows ~6 % of the image width at 2 s
        boxes["lower_body"] = Box(280, 290, 360 + widen, 480)
        seq.append((10.0 + i / FPS, boxes))
    assert len(_run(seq)[0]) == 1
    # tracked when configured: then the same change breaks the hold and nothing is static
    tracked = StaticPoseConfig(tracked_parts=StaticPoseConfig().tracked_parts + ("lower_body",))
    assert _run(seq, tracked)[0] == []


def test_a_dropout_longer_than_max_glitch_s_breaks_the_hold_at_its_first_frame():
    # 0.3 s without the left lower arm (> 0.2 s), then back: the hold broke when the arm went.
    seq = _hold(0.0, 4.5)
    seq += [(4.5 + k / FPS, _boxes(drop=("left_lower_arm",))) for k in range(1, 10)]
    seq += _hold(4.5 + 10 / FPS, 1.0)
    detected, ended = _run(seq)
    assert len(detected) == 1 and abs(ended[0].t_end - (4.5 + 1 / FPS)) < 1e-9
    # the same 0.3 s at 5 fps is 2 frames: the rule is source time, not frames
    seq5 = [(i * 0.2, _boxes()) for i in range(23)] + [(4.6, _boxes(drop=("left_lower_arm",))),
                                                       (4.8, _boxes(drop=("left_lower_arm",)))]
    seq5 += [(5.0 + i * 0.2, _boxes()) for i in range(5)]
    detected, ended = _run(seq5)
    assert len(detected) == 1 and ended[0].t_end == 4.6


def test_a_hold_that_begins_while_settling_is_kept():
    # The last 0.3 s of a movement drifts 14 px (0.4 px per frame would never break a frame-to-
    # frame check), then the pose is held still for 5 s at dx=14: the settled pose is 14 px
    # (2.2 % of 640) from the hold's first frame, and sway of +-3 px around it would push a
    # first-frame reference past 2.5 %. Against the hold's mean it stays well inside.
    rng = np.random.default_rng(5)
    seq = [(k / FPS, _boxes(dx=int(round(k * 14 / 9)))) for k in range(10)]
    seq += [((10 + i) / FPS, _boxes(dx=14 + int(rng.integers(-3, 4)))) for i in range(int(5 * FPS))]
    detected, ended = _run(seq)
    assert len(detected) == 1 and detected[0].t_start == 0.0 and len(ended) == 1
    assert ended[0].t_end == seq[-1][0]


def test_a_part_straddling_the_sliver_limit_does_not_break_the_hold():
    # A peeking hand whose box is 7.5-8.5 % of the upper trunk's (the limit is 8 %), switching
    # side of the limit every 10 frames (longer than max_glitch_s), while the pose is held.
    trunk_area = 100 * 120
    seq = []
    for i in range(int(5 * FPS)):
        boxes = _boxes(drop=("left_lower_arm",))
        side = 31 if (i // 10) % 2 else 30  # 31 x 31 = 961 px (8.0 %), 30 x 30 = 900 px (7.5 %)
        assert (side * side > 0.08 * trunk_area) == bool((i // 10) % 2)
        boxes["left_lower_arm"] = Box(380, 250, 380 + side, 250 + side)
        seq.append((i / FPS, boxes))
    detected, _ = _run(seq)
    assert len(detected) == 1 and detected[0].t_start == 0.0
    # without the marginal band the same sequence never holds 4 s
    assert _run(seq, StaticPoseConfig(marginal_band=0.0))[0] == []


def test_a_hand_coming_out_fully_from_behind_the_back_is_a_change():
    seq = []
    for i in range(int(6 * FPS)):
        boxes = _boxes(drop=("left_lower_arm",))
        boxes["left_lower_arm"] = Box(380, 250, 410, 280) if i < 3 * FPS else Box(380, 200, 400, 280)
        seq.append((i / FPS, boxes))
    detected, _ = _run(seq)
    assert detected == []


def test_sliver_ratio_is_the_limit_measure_boxes_applies():
    # 31 x 31 px beside a 100 x 120 px upper trunk: 961 / (0.08 x 12000) = 1.001 (area decides;
    # 31 / 480 / 0.025 = 2.58 by height); 20 x 20 px: 0.42, below 1 - marginal_band: absent
    cfg = StaticPoseConfig()
    trunk = Box(270, 110, 370, 230)
    assert abs(sliver_ratio(Box(0, 0, 31, 31), trunk, SIZE) - 961 / 960) < 1e-9
    assert abs(sliver_ratio(Box(0, 0, 31, 31), None, SIZE) - 31 / 480 / 0.025) < 1e-9
    for side, present, marginal in ((31, True, True), (20, False, None), (60, True, False)):
        boxes = _boxes(drop=("left_lower_arm",))
        boxes["left_lower_arm"] = Box(380, 250, 380 + side, 250 + side)
        m = measure_boxes(boxes, SIZE, config=cfg)["left_lower_arm"]
        r = sliver_ratio(boxes["left_lower_arm"], boxes["upper_trunk"], SIZE, config=cfg)
        assert (m is not None) == present == (r >= 1 - cfg.marginal_band)
        if present:
            assert m.marginal == marginal == (r < 1 + cfg.marginal_band)


def test_an_occluded_part_is_estimated_from_its_adjoining_part():
    """Paper, Results: occluded parts are estimated "from previous frames and the present location
    of adjoining body parts" (StaticPoseConfig.estimate_occluded_s). A lower arm hidden for 0.5 s at a time
    (longer than max_glitch_s) while its upper arm stays: the hold goes on; hidden while its
    upper arm moves 20 px: a change; with no upper arm seen: a change as before."""

    def boxes(i, upper_dx=0, upper=True):
        b = _boxes(drop=("left_lower_arm",) if (i // 15) % 2 else ())
        b["left_upper_arm"] = Box(375 + upper_dx, 120, 405 + upper_dx, 200) if upper else None
        return b

    seq = [(i / FPS, boxes(i)) for i in range(int(5 * FPS))]
    detected, _ = _run(seq, estimate_occluded_s=1.5)
    assert len(detected) == 1 and detected[0].t_start == 0.0
    assert _run(seq)[0] == []  # off: each hiding broke the hold
    moved = [(i / FPS, boxes(i, upper_dx=20 if i >= 2 * FPS else 0)) for i in range(int(5 * FPS))]
    assert _run(moved, estimate_occluded_s=1.5)[0] == []  # 2 s, then 3 s: neither 4 s
    no_upper = [(i / FPS, boxes(i, upper=False)) for i in range(int(5 * FPS))]
    assert _run(no_upper, estimate_occluded_s=1.5)[0] == []


def test_a_part_missing_longer_than_the_estimate_window_is_gone_from_its_first_missing_frame():
    """An arm moved behind the back while its upper arm stays: estimated for estimate_occluded_s,
    then a change that ended the static pose at the frame the lower arm went missing."""
    def boxes(i):
        b = _boxes(drop=("left_lower_arm",) if i >= 5 * FPS else ())
        b["left_upper_arm"] = Box(375, 120, 405, 200)
        return b

    seq = [(i / FPS, boxes(i)) for i in range(int(9 * FPS))]
    detected, ended = _run(seq, estimate_occluded_s=1.5)
    assert len(detected) == 1 and detected[0].t_start == 0.0
    assert abs(ended[0].t_end - 5.0) < 1e-9  # not 6.5 s, when it was found gone


def test_the_pipeline_estimates_occluded_parts_by_default():
    """StaticPoseConfig.estimate_occluded_s (on at 1 s, the pipeline's static_pose config): the
    hidden-forearm hold above is held."""
    from woz_console.perception.pipeline import PipelineConfig

    window = PipelineConfig().static_pose.estimate_occluded_s
    seq = []
    for i in range(int(5 * FPS)):
        b = _boxes(drop=("left_lower_arm",) if (i // 15) % 2 else ())
        b["left_upper_arm"] = Box(375, 120, 405, 200)
        seq.append((i / FPS, b))
    assert window >= 0.5  # (each hiding lasts 0.5 s)
    assert len(_run(seq, estimate_occluded_s=window)[0]) == 1
