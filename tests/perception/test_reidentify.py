"""Re-identification after a loss (reidentify.py, InitialisationTracker): the same person is restored, another is new."""

import dataclasses

import numpy as np
import pytest

from p1_constructed_scene import person_frame
from woz_console.perception import reidentify as reid
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.init_tracker import InitialisationTracker
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.types import Foreground

CFG = SegmentationConfig()
ICFG = CFG.initialisation
OTHER_SKIN = (95, 60, 45)  # darker skin, inside Chai & Ngan too, r/g far from the default's


def _frame(t, **kw):
    fr, _ = person_frame(t_s=t, **kw)
    return fr, extract_foreground(fr, config=CFG)


def _initialised(tr):
    st = tr.initial_state()
    for t in (0.0, 1.2):
        fr, fg = _frame(t)
        st, init = tr.update(st, fr, fg, t)
    assert st.phase == "done" and init is not None and st.look is not None
    return st, init, fr


def _lose(tr, st, fr, t):
    empty = Foreground(np.zeros(fr.depth_m.shape, bool), False, "nobody in range")
    st, init = tr.update(st, fr, empty, t)
    return st, init


def test_the_start_pose_look_measures_stature_skin_and_shirt():
    tr = InitialisationTracker(CFG)
    st, init, fr = _initialised(tr)
    look = st.look
    assert look.top_m == pytest.approx(init.head_top_height_m, abs=0.03)
    assert look.face_rg is not None and look.shirt_rg is not None
    # the face's median chroma is the skin's (224, 172, 140), the shirt's is not
    assert look.face_rg[0] == pytest.approx(224 / 536, abs=0.01)
    assert abs(look.shirt_rg[0] - look.face_rg[0]) > 0.02


@pytest.mark.parametrize("kw,verdict", [(dict(arms="crossed"), "same"),
                                        (dict(arms="sides", stature_m=1.87), "other"),
                                        (dict(arms="sides", skin=OTHER_SKIN), "other")])
def test_compare_tells_the_person_from_another(kw, verdict):
    tr = InitialisationTracker(CFG)
    st, init, _ = _initialised(tr)
    fr, fg = _frame(5.0, **kw)
    look = reid.look_of(fr, fg, init, config=ICFG, skin=CFG.skin)
    assert reid.compare(init, st.look, look, config=ICFG, skin=CFG.skin) == verdict


def test_compare_other_shirt_and_leaning():
    tr = InitialisationTracker(CFG)
    st, init, fr = _initialised(tr)
    look = st.look
    other_shirt = dataclasses.replace(look, shirt_rg=(look.shirt_rg[0] + 2 * ICFG.reid_clothes_rg, look.shirt_rg[1]))
    assert reid.compare(init, st.look, other_shirt, config=ICFG, skin=CFG.skin) == "other"
    leaning = dataclasses.replace(look, top_m=look.top_m - 0.10)  # crown lower: leaning forward
    assert reid.compare(init, st.look, leaning, config=ICFG, skin=CFG.skin) == "same"
    no_face = dataclasses.replace(look, face_rg=None)  # turned away: cannot tell
    assert reid.compare(init, st.look, no_face, config=ICFG, skin=CFG.skin) == "unsure"


def test_the_same_person_back_after_a_long_loss_is_restored_in_any_pose():
    tr = InitialisationTracker(CFG)
    st, init, fr = _initialised(tr)
    st, _ = _lose(tr, st, fr, 1.5)
    st, gone = _lose(tr, st, fr, 1.5 + ICFG.lost_s + 0.5)
    assert st.phase == "waiting" and gone is None
    t = 1.5 + ICFG.lost_s + 1.0
    fr2, fg2 = _frame(t, arms="crossed")  # not the start pose
    st, back = tr.update(st, fr2, fg2, t)
    assert st.phase == "done" and back is init


@pytest.mark.parametrize("kw", [dict(skin=OTHER_SKIN), dict(stature_m=1.87)])
def test_another_person_after_a_long_loss_is_new(kw):
    tr = InitialisationTracker(CFG)
    st, init, fr = _initialised(tr)
    st, _ = _lose(tr, st, fr, 1.5)
    st, _ = _lose(tr, st, fr, 1.5 + ICFG.lost_s + 0.5)
    t = 1.5 + ICFG.lost_s + 1.0
    fr2, fg2 = _frame(t, arms="crossed", **kw)
    st, back = tr.update(st, fr2, fg2, t)
    assert st.phase == "waiting" and back is None


@pytest.mark.parametrize("kw,same", [(dict(), True), (dict(skin=OTHER_SKIN), False), (dict(stature_m=1.87), False)])
def test_back_within_lost_s_at_the_same_place(kw, same):
    # The evaluation set's next person enters 1 s after the last one left, where they stood:
    # without a jump of the foreground they were taken for the last person.
    tr = InitialisationTracker(CFG)
    st, init, fr = _initialised(tr)
    st, _ = _lose(tr, st, fr, 1.5)
    fr2, fg2 = _frame(2.5, arms="crossed", **kw)
    st, back = tr.update(st, fr2, fg2, 2.5)
    if same:
        assert st.phase == "done" and back is init
    else:
        assert st.phase == "waiting" and back is None and "another person" in st.reason
        # (in the start pose, the new person's hold begins on that very frame)
        tr = InitialisationTracker(CFG)
        st, init, fr = _initialised(tr)
        st, _ = _lose(tr, st, fr, 1.5)
        fr2, fg2 = _frame(2.5, arms="sides", **kw)
        st, back = tr.update(st, fr2, fg2, 2.5)
        assert st.phase == "holding" and back is None and st.hold_start_t_s == 2.5


def test_an_unreachable_place_is_not_the_person():
    # Seen 0.1 s ago 2 m away: nobody walks that fast (a look-alike, or the foreground elsewhere).
    assert not reid.reachable(0.1, 4.0, 0.0, 2.0, 0.0, config=ICFG)
    assert reid.reachable(2.0, 4.0, 0.0, 2.0, 0.0, config=ICFG)
