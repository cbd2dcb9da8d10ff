"""Step 2 (paper II-C): the start pose, stature -> waist/hip heights, the vertical, and the tracker."""

import dataclasses
import math

import numpy as np
import pytest

from p1_constructed_scene import person_frame
from woz_console.perception import anthropometry as anth
from woz_console.perception.floor_plane import FloorTrack, track_floor
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.init_tracker import InitialisationTracker
from woz_console.perception.initialisation import (detect_initialisation, estimate_vertical, person_points,
                                                   section_centre_axis)
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.types import Foreground

CFG = SegmentationConfig()


def _init(**kw):
    frame, truth = person_frame(**kw)
    return frame, extract_foreground(frame, config=CFG)


@pytest.mark.parametrize("stature,dist", [(1.55, 2.0), (1.75, 2.8), (1.92, 3.4)])
def test_stature_and_derived_heights(stature, dist):
    frame, fg = _init(stature_m=stature, dist_m=dist, noise_m=0.002)
    init = detect_initialisation(frame, fg, config=CFG)
    assert init, init
    # The drawn head top is at 1.003 H (the hair cap); robust top = 99.5th percentile.
    assert init.stature_m == pytest.approx(stature, abs=0.04)
    floor_h = init.head_top_height_m - init.stature_m
    assert init.waist_height_m == pytest.approx(floor_h + anth.WAIST_HEIGHT_RATIO * init.stature_m)
    assert init.hip_height_m == pytest.approx(floor_h + anth.HIP_HEIGHT_RATIO * init.stature_m)
    assert init.hip_height_m < init.waist_height_m < init.shoulder_height_m < init.head_top_height_m
    assert init.vertical_source == "floor"
    assert floor_h == pytest.approx(-1.2, abs=0.03)  # camera 1.2 m above the floor


def test_vertical_from_a_pitched_camera():
    frame, fg = _init(dist_m=2.6, pitch_deg=7.0)
    init = detect_initialisation(frame, fg, config=CFG)
    assert init and init.vertical_source == "floor"
    p = math.radians(7.0)
    ang = math.degrees(math.acos(np.dot(init.up_cam, [0.0, -math.cos(p), -math.sin(p)])))
    assert ang < 1.0
    assert init.stature_m == pytest.approx(1.75, abs=0.06)


def _person_only(frame, fg):
    """The frame with nothing but the person's depth (no floor to fit) and its floorless foreground."""
    depth = frame.depth_m.copy()
    depth[~fg.mask] = 0
    return dataclasses.replace(frame, depth_m=depth), dataclasses.replace(fg, floor_plane=None)


def test_vertical_fallbacks_without_a_floor():
    frame, fg = _init(dist_m=2.6)
    frame2, no_floor = _person_only(frame, fg)
    up, source, _ = estimate_vertical(frame2, no_floor, config=CFG)
    assert source == "init_pose"
    assert math.degrees(math.acos(np.dot(up, [0, -1, 0]))) < 5
    flat = Foreground(np.zeros_like(fg.mask), True)
    up, source, _ = estimate_vertical(frame2, flat, config=CFG)
    assert source == "camera_y" and tuple(up) == (0.0, -1.0, 0.0)


@pytest.mark.parametrize("kw", [dict(dist_m=2.6), dict(dist_m=2.0, pitch_deg=7.0),
                                dict(dist_m=3.2, noise_m=0.004), dict(dist_m=1.8, stature_m=1.6)])
def test_body_axis_through_the_sections_centres_not_the_front_surface(kw):
    # The constructed person stands upright: the axis through the silhouette rows' section
    # centres is the vertical within ~1 deg; the principal axis of the visible front surface
    # (chest and face nearer the camera than the shins) is 1.8-3.2 deg off in pitch.
    frame, _ = person_frame(**kw)
    fg = extract_foreground(frame, config=CFG)
    p = math.radians(kw.get("pitch_deg", 0.0))
    true_up = np.array([0.0, -math.cos(p), -math.sin(p)])
    axis = section_centre_axis(frame, fg.mask, CFG)
    assert axis is not None
    assert math.degrees(math.acos(min(1.0, float(axis @ true_up)))) < 1.2
    pts = person_points(frame, fg.mask)
    _, _, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)
    front = vt[0] if vt[0][1] < 0 else -vt[0]
    assert math.degrees(math.acos(min(1.0, float(front @ true_up)))) > 1.5


def test_body_axis_needs_a_silhouette():
    frame, _ = person_frame(dist_m=2.6)
    few = np.zeros(frame.depth_m.shape, bool)
    few[200:220, 300:340] = True  # 10 sampled rows: no body
    assert section_centre_axis(frame, few, CFG) is None
    lying = np.zeros(frame.depth_m.shape, bool)
    for k in range(300):  # a person-wide band running 60 deg from the image's vertical
        lying[100 + k // 3, 100 + k: 130 + k] = True
    assert section_centre_axis(frame, lying, CFG) is None


def test_the_section_centre_axis_is_the_vertical_when_switched_on():
    frame, fg = _init(dist_m=2.6)
    frame2, no_floor = _person_only(frame, fg)
    on = dataclasses.replace(CFG, initialisation=dataclasses.replace(CFG.initialisation,
                                                                       body_axis_section_centres=True))
    up_on, source, _ = estimate_vertical(frame2, no_floor, config=on)
    up_off, _, _ = estimate_vertical(frame2, no_floor, config=CFG)
    assert source == "init_pose"
    err = lambda u: math.degrees(math.acos(min(1.0, float(np.dot(u, [0.0, -1.0, 0.0])))))
    assert err(up_on) < 1.2 < 1.5 < err(up_off)


@pytest.mark.parametrize("arms,reason", [("crossed", "arms not hanging"), ("hand_on_head", "arms not hanging"),
                                         ("behind", "arms not hanging")])
def test_other_poses_are_not_the_start_pose(arms, reason):
    frame, fg = _init(arms=arms, dist_m=2.4)
    res = detect_initialisation(frame, fg, config=CFG)
    assert not res and reason in res.reason


def test_too_close_is_a_clear_failure():
    frame, fg = _init(dist_m=1.1)
    res = detect_initialisation(frame, fg, config=CFG)
    assert not res and "out of view" in res.reason


def _frames(seq):
    for t, kw in seq:
        fr, _ = person_frame(t_s=t, **kw)
        yield t, fr, extract_foreground(fr, config=CFG)


def test_tracker_confirms_a_held_start_pose_within_3_s_and_resets_for_a_new_person():
    tr = InitialisationTracker(CFG)
    st = tr.initial_state()
    assert st.phase == "waiting"
    seen = []
    seq = [(0.0, dict(arms="crossed"))] + [(0.2 + 0.25 * i, dict(arms="sides", dist_m=2.4)) for i in range(7)]
    # (the new person is taller: the same person walking there would be re-identified)
    seq += [(2.2, dict(arms="crossed", dist_m=2.4)), (2.4, dict(arms="sides", dist_m=3.3, stature_m=1.9)),
            (2.5, dict(arms="sides", dist_m=3.3, stature_m=1.9)), (2.7, dict(arms="sides", dist_m=3.3, stature_m=1.9))]
    for t, fr, fg in _frames(seq):
        st, init = tr.update(st, fr, fg, t)
        seen.append((t, st.phase, init))
    assert seen[0][1] == "waiting" and seen[0][2] is None
    assert seen[1][1] == "holding"
    done = [t for t, phase, init in seen if phase == "done"]
    assert done and done[0] - 0.2 >= CFG.initialisation.hold_s and done[0] - 0.2 <= 3.0
    init = seen[7][2]
    assert init is not None and init.stature_m == pytest.approx(1.75, abs=0.04)
    # Once done, other poses keep the initialisation (same person)...
    assert seen[8][1] == "done" and seen[8][2] is init
    # ...but a jump of 0.9 m in depth to someone in the start pose is a new person: not on its
    # first frame (one frame elsewhere is how the foreground flips to furniture), their hold
    # begins on the second, and staying there (nobody back at the person's place) keeps it so.
    assert seen[9][1] == "done" and seen[9][2] is None
    assert seen[10][1] == "holding" and seen[10][2] is None and st.hold_start_t_s == 2.5
    assert seen[11][1] == "holding" and seen[11][2] is None
    st = tr.request_reinitialise(st)
    assert st.phase == "waiting" and "re-initialisation" in st.reason


def test_tracker_keeps_the_person_through_a_one_frame_jump_of_the_foreground():
    # Tuning seed 11: for single frames the foreground picked a cabinet 1.4 m to the side; that
    # reset the initialisation and every later hold of the person was lost.
    tr = InitialisationTracker(CFG)
    st = tr.initial_state()
    seq = [(0.0, dict(arms="sides")), (1.2, dict(arms="sides")), (1.3, dict(arms="crossed", dist_m=3.3)),
           (1.4, dict(arms="crossed")), (1.5, dict(arms="crossed", dist_m=3.3)), (1.6, dict(arms="crossed")),
           (2.5, dict(arms="crossed"))]
    phases = []
    for t, fr, fg in _frames(seq):
        st, init = tr.update(st, fr, fg, t)
        phases.append((st.phase, init))
    first = phases[1][1]
    assert phases[1][0] == "done" and first is not None
    # (no new person: the jumped frames are not the person, so they get no initialisation, and
    # the phase stays "done" -- no "a new person appeared" churn)
    assert [p for p, _ in phases[2:]] == ["done", "done", "done", "done", "done"]
    assert [i is first for _, i in phases[2:]] == [False, True, False, True, True]
    assert phases[2][1] is None and phases[4][1] is None
    # ...back only after new_person_confirm_s, someone of another skin colour is a new person,
    # while the person themselves (same stature, skin and clothes) is re-identified
    late = 1.3 + CFG.initialisation.new_person_confirm_s + 0.2
    for back, expect in ((dict(arms="crossed", skin=(95, 60, 45)), None), (dict(arms="crossed"), "first")):
        tr2 = InitialisationTracker(CFG)
        st = tr2.initial_state()
        for t, fr, fg in _frames([(0.0, dict(arms="sides")), (1.2, dict(arms="sides")),
                                  (1.3, dict(arms="crossed", dist_m=3.3)), (late, back)]):
            st, init = tr2.update(st, fr, fg, t)
            first = init if t == 1.2 else first
        if expect is None:
            assert st.phase == "waiting" and init is None
        else:
            assert st.phase == "done" and init is first


def test_a_taller_person_stepping_in_after_a_jump_is_a_new_person():
    # Tuning seed 11: person 2 (1.87 m) appeared where person 1 (1.75 m) had stood just after a
    # jump of the foreground; taking them for person 1 gave them person 1's initialisation.
    tr = InitialisationTracker(CFG)
    st = tr.initial_state()
    seq = [(0.0, dict(arms="sides")), (1.2, dict(arms="sides")), (1.3, dict(arms="crossed", dist_m=3.3)),
           (1.4, dict(arms="crossed", stature_m=1.87))]
    for t, fr, fg in _frames(seq):
        st, init = tr.update(st, fr, fg, t)
    assert st.phase == "waiting" and init is None


def test_tracker_keeps_the_initialisation_briefly_when_the_person_is_lost():
    tr = InitialisationTracker(CFG)
    st = tr.initial_state()
    for t, fr, fg in _frames([(0.0, dict(arms="sides")), (1.2, dict(arms="sides"))]):
        st, init = tr.update(st, fr, fg, t)
    assert st.phase == "done" and init is not None
    empty = Foreground(np.zeros_like(fg.mask), False, "nobody in range")
    # (a glitch's length of it -- new_person_confirm_s -- is not reported as lost)
    st, again = tr.update(st, fr, empty, 1.3)
    assert st.phase == "done" and again is init and st.away_t_s == 1.3
    st, again = tr.update(st, fr, empty, 1.3 + CFG.initialisation.new_person_confirm_s + 0.1)
    assert st.phase == "lost" and again is init and st.away_t_s == 1.3
    st, gone = tr.update(st, fr, empty, 1.2 + CFG.initialisation.lost_s + 0.5)
    assert st.phase == "waiting" and gone is None


def test_tracker_hold_survives_a_one_frame_dropout_but_not_a_long_one():
    # A single frame without a usable start pose (foreground glitch) must not restart the hold
    # (that churn kept a person from ever initialising); a longer gap does restart it.
    tr = InitialisationTracker(CFG)
    gap = CFG.initialisation.hold_gap_s
    st = tr.initial_state()
    (t0, fr, fg), = _frames([(0.0, dict(arms="sides"))])
    st, _ = tr.update(st, fr, fg, 0.0)
    assert st.phase == "holding"
    empty = Foreground(np.zeros_like(fg.mask), False, "nobody in range")
    st, _ = tr.update(st, fr, empty, 0.1)
    assert st.phase == "holding" and st.hold_start_t_s == 0.0
    st, init = tr.update(st, fr, fg, CFG.initialisation.hold_s + 0.05)
    assert st.phase == "done" and init is not None
    st = tr.initial_state()
    st, _ = tr.update(st, fr, fg, 0.0)
    st, _ = tr.update(st, fr, empty, gap + 0.1)
    assert st.phase == "waiting"


@pytest.mark.parametrize("seed", [2, 3])
def test_chest_half_breadth_is_measured_in_the_start_pose(seed):
    # Seeded synthetic people (girth varies between them): the chest's half-breadth from the
    # start pose's silhouette minus a hanging upper arm, against the true upper trunk's extent.
    from kinect_io.body import PartLabel
    from kinect_io.synthetic import evaluation_scenarios
    from woz_console.perception.body_geometry import body_geometry
    from woz_console.perception.types import Box

    ev = evaluation_scenarios(seed=seed, n_poses=1, per_person=1)
    frame = ev.open(realtime=False).read_frame(int(2.0 * ev.scenario.fps))
    init = detect_initialisation(frame, extract_foreground(frame, config=CFG), config=CFG)
    assert init, init
    h, w = frame.depth_m.shape
    lat = body_geometry(frame, Box(0, 0, w, h), init.up_cam).lateral_m
    trunk = (frame.ground_truth.labels == PartLabel.UPPER_TRUNK) & np.isfinite(lat)
    true_half = float(np.percentile(np.abs(lat[trunk] - np.median(lat[trunk])), 98))
    assert init.chest_half_breadth_m is not None
    assert abs(init.chest_half_breadth_m - true_half) < 0.015


# --- Seeded synthetic people that used to fail the start pose (tuning seeds, session 3) ---------
_EVAL_CACHE: dict = {}
CFG_CLOTHES = dataclasses.replace(CFG, initialisation=dataclasses.replace(CFG.initialisation, skin_coloured_clothes=True))


@pytest.mark.parametrize("seed,hold_id,later_hold_id", [
    (1, 12, 14),  # salmon shirt on light skin
    (17, 12, 15),  # beige shirt and bare arms at 2.3 m: face, neck and shirt one Chai & Ngan region
])
def test_a_shirt_of_the_skins_colour_gets_its_own_model_and_is_not_skin_later(seed, hold_id, later_hold_id):
    # The shirt's r, g lie within the face model's spread (session 3: "no face visible" for the
    # whole start pose). Sampled on the trunk in the start pose, it becomes a clothes model:
    # the person initialises with the default config, and in a later hold the shirt is not skin.
    from kinect_io.body import PartLabel
    from woz_console.perception.skin import detect_skin

    frame, hold = _eval_frame(seed, hold_id, 1.0)
    assert hold.pose_name == "init"
    fg = extract_foreground(frame, config=CFG)
    init = detect_initialisation(frame, fg, config=CFG)
    assert init, init
    assert len(init.skin_rg) in (10, 15)  # skin + shirt (+ trousers)
    assert abs(init.stature_m - hold.stature_m) < 0.04, (init.stature_m, hold.stature_m)
    later, lhold = _eval_frame(seed, later_hold_id, 2.0)
    assert lhold.person_seed == hold.person_seed
    lfg = extract_foreground(later, config=CFG)
    labels = later.ground_truth.labels
    shirt = np.isin(labels, [PartLabel.UPPER_TRUNK, PartLabel.LOWER_TRUNK])
    skin = np.isin(labels, [PartLabel.HEAD, PartLabel.LEFT_LOWER_ARM, PartLabel.RIGHT_LOWER_ARM])
    plain = detect_skin(later, lfg, config=CFG)
    face_only = detect_skin(later, lfg, config=CFG, model=init.skin_rg[:5])
    own = detect_skin(later, lfg, config=CFG, model=init.skin_rg)
    assert (face_only & shirt).sum() > 0.5 * (plain & shirt).sum() > 500  # the face model alone keeps it
    assert (own & shirt).sum() < 0.1 * (plain & shirt).sum()  # (specks, and rims where arms cross it)
    assert (own & skin).sum() > 0.8 * (face_only & skin).sum()


def _eval_frame(seed: int, hold_id: int, dt_s: float):
    from kinect_io.synthetic import evaluation_scenarios

    if seed not in _EVAL_CACHE:
        ev = evaluation_scenarios(seed=seed, n_poses=30, per_person=5)
        _EVAL_CACHE[seed] = (ev, ev.open(realtime=False))
    ev, src = _EVAL_CACHE[seed]
    hold = next(h for h in ev.holds if h.hold_id == hold_id)
    return src.read_frame(int(round((hold.t_start_s + dt_s) * ev.scenario.fps))), hold


@pytest.mark.parametrize("seed,hold_id,why", [
    (23, 6, "dark skin, cream shirt: the Chai & Ngan map joins face and shirt; rg chromaticity does not"),
    (1, 12, "a salmon shirt of the light skin's own chromaticity: face cut at the shoulder line"),
    (8, 6, "a beige shirt joins the hanging arms: lower arms below the elbow, beside the hips"),
])
def test_skin_coloured_shirts_still_initialise(seed, hold_id, why):
    frame, hold = _eval_frame(seed, hold_id, 1.0)
    assert hold.pose_name == "init"
    init = detect_initialisation(frame, extract_foreground(frame, config=CFG), config=CFG_CLOTHES)
    assert init, (why, init)
    assert abs(init.stature_m - hold.stature_m) < 0.04, (why, init.stature_m, hold.stature_m)


def test_rg_face_model_drops_a_light_shirt_on_dark_skin():
    from kinect_io.body import PartLabel
    from woz_console.perception.skin import detect_skin

    frame, _ = _eval_frame(23, 6, 1.0)
    fg = extract_foreground(frame, config=CFG)
    init = detect_initialisation(frame, fg, config=CFG)
    assert init and init.skin_rg
    shirt = np.isin(frame.ground_truth.labels, [PartLabel.UPPER_TRUNK, PartLabel.LOWER_TRUNK])
    plain = detect_skin(frame, fg, config=CFG)
    own = detect_skin(frame, fg, config=CFG, model=init.skin_rg)
    arms = np.isin(frame.ground_truth.labels, [PartLabel.LEFT_LOWER_ARM, PartLabel.RIGHT_LOWER_ARM])
    assert (plain & shirt).sum() > 2000  # the cream shirt is "skin" to Chai & Ngan
    assert (own & shirt).sum() < 0.1 * (plain & shirt).sum()
    assert (own & arms).sum() > 0.9 * (plain & arms).sum()


def test_no_floor_in_view_stature_from_the_hanging_hands():
    # Camera pitched up, person at 2.4 m: neither floor nor feet in view (only the top of a box
    # low in the room, a horizontal surface 0.2 m above the floor). Stature comes from the
    # fingertips (0.623 H below the head top) and says so.
    frame, hold = _eval_frame(1, 18, 1.0)
    init = detect_initialisation(frame, extract_foreground(frame, config=CFG), config=CFG)
    assert init, init
    assert init.stature_source == "fingertips"
    assert abs(init.stature_m - hold.stature_m) < 0.08, (init.stature_m, hold.stature_m)


@pytest.mark.parametrize("seed,hold_id", [(23, 20), (1, 21), (8, 32)])
def test_fallbacks_do_not_take_other_poses_for_the_start_pose(seed, hold_id):
    # Skin-coloured trousers with the hands behind the back (23/20); hands clasped in front with
    # a skin-coloured shirt (1/21, 8/32): neither is arms hanging at the sides.
    frame, hold = _eval_frame(seed, hold_id, 2.0)
    assert hold.arm_config in ("both_behind_back", "hands_clasped_front")
    det = detect_initialisation(frame, extract_foreground(frame, config=CFG), config=CFG_CLOTHES)
    assert not det, (hold.arm_config, det)


@pytest.mark.parametrize("config", [CFG, CFG_CLOTHES], ids=["clothes_models", "clothes_fallback"])
def test_tracker_confirms_a_skin_coloured_shirt_within_3_s(config):
    ev_frame, hold = _eval_frame(1, 12, 0.0)
    ev, src = _EVAL_CACHE[1]
    tracker = InitialisationTracker(config)
    state = tracker.initial_state()
    fps = ev.scenario.fps
    start = int(round(hold.t_start_s * fps))
    confirmed = None
    floor = FloorTrack()
    for k in range(start, start + int(3.0 * fps), 2):  # every other frame: 15 fps is enough
        frame = src.read_frame(k)
        floor = track_floor(floor, frame, config=CFG.floor)  # as the pipeline does
        fg = extract_foreground(frame, config=CFG, floor=floor.fit)
        state, confirmed = tracker.update(state, frame, fg, frame.t_s)
        if confirmed is not None:
            break
    assert confirmed is not None, state.reason
    assert confirmed.t_s - hold.t_start_s <= 3.0


def _cabinet(frame):
    """The foreground of tuning seed 11's flips: a box-shaped object 1.4 m beside the person, no face."""
    from woz_console.perception.types import Box
    mask = np.zeros(frame.depth_m.shape, bool)
    mask[348:480, 8:130] = True
    return Foreground(mask, True, "", 2.68, 1, None, (Box(8, 348, 130, 480),))


def test_a_foreground_jumping_to_furniture_is_not_a_new_person():
    # Tuning seed 11 (2.9-3.5 m): the foreground picked a cabinet 1.4 m aside for single frames
    # and for whole holds; each flip was "a new person appeared" (160 phase changes in 230 s).
    tr = InitialisationTracker(CFG)
    st = tr.initial_state()
    for t, fr, fg in _frames([(0.0, dict(arms="sides", dist_m=2.8)), (1.2, dict(arms="sides", dist_m=2.8))]):
        st, first = tr.update(st, fr, fg, t)
    assert st.phase == "done" and first is not None
    cab = _cabinet(fr)
    phases = []
    # flips of one frame, then 1 s on the cabinet (longer than a glitch), each time back in another pose
    seq = [(1.3, None), (1.33, dict(arms="crossed", dist_m=2.8)), (1.4, None), (1.43, dict(arms="crossed", dist_m=2.8))]
    seq += [(1.5 + 0.1 * i, None) for i in range(11)] + [(2.63, dict(arms="crossed", dist_m=2.8))]
    for t, kw in seq:
        if kw is None:
            st, init = tr.update(st, fr, cab, t)
        else:
            fr2, _ = person_frame(t_s=t, **kw)
            st, init = tr.update(st, fr2, extract_foreground(fr2, config=CFG), t)
        phases.append((t, st.phase, init, st.reason))
    assert not any("new person" in r or "another person" in r for _, _, _, r in phases)
    # the cabinet's frames get no initialisation (they are not the person); the person's do
    assert all((init is None) == (kw is None) for (_, _, init, _), (_, kw) in zip(phases, seq))
    assert all(init is first for _, _, init, _ in phases if init is not None)
    # "done" through the flips, "lost" only once the cabinet lasts longer than a glitch
    confirm = CFG.initialisation.new_person_confirm_s
    assert all(p == ("done" if t - 1.5 <= confirm + 1e-9 or init is not None else "lost")
               for t, p, init, _ in phases)
    assert phases[-2][1] == "lost" and phases[-1][1] == "done"
    assert "keeping their initialisation" in phases[-2][3]


def test_furniture_for_longer_than_lost_s_then_the_person_is_re_identified():
    tr = InitialisationTracker(CFG)
    st = tr.initial_state()
    for t, fr, fg in _frames([(0.0, dict(arms="sides", dist_m=2.8)), (1.2, dict(arms="sides", dist_m=2.8))]):
        st, first = tr.update(st, fr, fg, t)
    cab = _cabinet(fr)
    for t in np.arange(1.3, 1.3 + CFG.initialisation.lost_s + 0.5, 0.25):
        st, init = tr.update(st, fr, cab, float(t))
        assert init is None
    assert st.phase == "waiting" and st.known is not None
    t = 1.3 + CFG.initialisation.lost_s + 1.0
    for kw, back in ((dict(arms="crossed", dist_m=2.8, skin=(95, 60, 45)), None),
                     (dict(arms="crossed", dist_m=2.8), first)):
        fr2, _ = person_frame(t_s=t, **kw)
        st2, init = tr.update(st, fr2, extract_foreground(fr2, config=CFG), t)
        assert init is back and st2.phase == ("done" if back is not None else "waiting")
