"""Static pose [II-E]: a broken run begun again at an earlier frame of it (StaticPoseConfig.rebase_step_s)."""

from test_static_pose import FPS, SIZE, _boxes, _run

from woz_console.perception import static_pose as sp
from woz_console.perception.classification_config import StaticPoseConfig

OFF = StaticPoseConfig(rebase_step_s=0.0)


def _settling_then_drift(tail_dx=15, tail_frames=12, drift_px=36, hold_s=4.6):
    """The run's first frames are the movement's tail (tail_dx px off, within the tolerance of
    the settled pose); then the pose, still, drifting drift_px over hold_s (sway); then a move."""
    t0 = 10.0
    seq = [(t0 + i / FPS, _boxes(dx=tail_dx)) for i in range(tail_frames)]
    t1 = t0 + tail_frames / FPS
    n = int(hold_s * FPS)
    seq += [(t1 + i / FPS, _boxes(dx=int(round(-drift_px * i / n)))) for i in range(n)]
    t2 = t1 + n / FPS
    seq += [(t2 + i / FPS, _boxes(dx=200)) for i in range(30)]
    return seq, t1


def test_a_run_begun_in_the_movements_tail_is_begun_again_after_it():
    seq, settled_t = _settling_then_drift()
    assert _run(seq, OFF)[0] == []  # the tail's frames in the mean: the hold breaks short of 4 s
    detected, ended = _run(seq)
    assert len(detected) == 1 and len(ended) == 1
    d = detected[0]
    assert d.t_start >= settled_t  # (begun again inside the still pose, not in the tail)
    assert d.t_detected - d.t_start >= 4.0 - 1e-9
    # every frame of the rebased run passes the rule: replaying from its start never breaks
    state = sp.StaticTrackerState()
    for t, boxes in seq:
        if t < d.t_start - 1e-9 or t > d.t_detected + 1e-9:
            continue
        state, upd = sp.update(state, boxes, t, image_size=SIZE, config=OFF)
        assert state.t_start == d.t_start
    assert upd.detected and upd.t_start == d.t_start


def test_a_slow_movement_is_still_no_static_pose():
    # 90 px (14 % of the width) over 5 s: no 4 s stretch of it is within 2.5 % of its own mean
    seq = [(10.0 + i / FPS, _boxes(dx=int(round(90 * i / 150)))) for i in range(151)]
    assert _run(seq)[0] == [] and _run(seq, OFF)[0] == []


def test_a_detected_pose_is_never_begun_again():
    # held 5 s (detected), then a change: the pose ends; no second pose inside the first
    seq = [(10.0 + i / FPS, _boxes()) for i in range(151)]
    seq += [(15.0 + (i + 1) / FPS, _boxes(dx=120)) for i in range(30)]
    detected, ended = _run(seq)
    assert len(detected) == 1 and len(ended) == 1 and ended[0].t_end > 15.0


def test_the_history_is_bounded_to_hold_s():
    cfg = StaticPoseConfig()
    state = sp.StaticTrackerState()
    # a pose that keeps jittering over the tolerance every 0.3 s: never detected, history kept short
    for i in range(300):
        dx = 40 if (i // 9) % 2 else 0
        state, _ = sp.update(state, _boxes(dx=dx), 10.0 + i / FPS, image_size=SIZE, config=cfg)
        if state.history:
            assert state.history[-1][0] - state.history[0][0] <= cfg.hold_s + 1e-9
