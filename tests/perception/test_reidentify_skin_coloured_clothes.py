"""A garment whose chromaticity lies within the person's skin model is still measured for re-identification (reidentify.look_of), so the person can be restored after a loss."""

import dataclasses

import pytest

from p1_constructed_scene import SHIRT_RGB, person_frame
from woz_console.perception import reidentify as reid
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.init_tracker import InitialisationTracker
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.skin import MODEL_LEN

CFG = SegmentationConfig()
ICFG = CFG.initialisation


def _initialised():
    tr = InitialisationTracker(CFG)
    st = tr.initial_state()
    for t in (0.0, 1.2):
        fr, _ = person_frame(t_s=t)
        st, init = tr.update(st, fr, extract_foreground(fr, config=CFG), t)
    assert st.phase == "done" and init is not None
    return init, fr


def _skin_model_on_the_shirt(init):
    """The person's skin model moved onto the shirt's chromaticity (a beige or brown shirt: the
    model is of normalised r, g alone), its spread kept."""
    s = sum(SHIRT_RGB)
    model = (SHIRT_RGB[0] / s, SHIRT_RGB[1] / s) + tuple(init.skin_rg[2:MODEL_LEN])
    return dataclasses.replace(init, skin_rg=model)


def test_a_skin_coloured_shirt_is_measured_whole():
    init, fr = _initialised()
    fg = extract_foreground(fr, config=CFG)
    plain = reid.look_of(fr, fg, init, config=ICFG, skin=CFG.skin)
    beige = _skin_model_on_the_shirt(init)
    look = reid.look_of(fr, fg, beige, config=ICFG, skin=CFG.skin)
    s = sum(SHIRT_RGB)
    assert look.shirt_rg == pytest.approx((SHIRT_RGB[0] / s, SHIRT_RGB[1] / s), abs=0.01)
    assert look.shirt_rg == pytest.approx(plain.shirt_rg, abs=0.01)  # the same garment, measured alike


def test_skin_on_a_garment_of_another_colour_is_still_left_out():
    # (the rule's other side: with the default model the shirt's pixels are not the skin's, and
    # the bare forearms crossed over it stay out of its sample)
    init, _ = _initialised()
    fr, _ = person_frame(t_s=5.0, arms="crossed")
    fg = extract_foreground(fr, config=CFG)
    look = reid.look_of(fr, fg, init, config=ICFG, skin=CFG.skin)
    s = sum(SHIRT_RGB)
    assert look.shirt_rg == pytest.approx((SHIRT_RGB[0] / s, SHIRT_RGB[1] / s), abs=0.01)
