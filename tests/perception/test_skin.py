"""Step 3 (paper II-D-1): Chai & Ngan YCbCr skin map, OpenCV's Y,Cr,Cb order, restricted to the foreground."""

import cv2
import numpy as np

from p1_constructed_scene import SKIN_DARK_RGB, SKIN_RGB, person_frame
from kinect_io.body import PartLabel
from kinect_io.frames import RGBDFrame
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig, SkinConfig
from woz_console.perception.skin import detect_skin, skin_map
from woz_console.perception.types import Foreground

CFG = SegmentationConfig()


def _rgb_from_ycrcb(y, cr, cb):
    px = np.array([[[y, cr, cb]]], np.uint8)
    return cv2.cvtColor(px, cv2.COLOR_YCrCb2RGB)


def test_cb_cr_ranges_and_channel_order():
    inside = _rgb_from_ycrcb(150, 150, 100)  # Cr 150 in 133-173, Cb 100 in 77-127
    swapped = _rgb_from_ycrcb(150, 100, 150)  # the same numbers in the wrong channels
    assert skin_map(inside, config=SkinConfig())[0, 0]
    assert not skin_map(swapped, config=SkinConfig())[0, 0]
    # The range edges (Chai & Ngan 1999): Cb 77..127, Cr 133..173 inclusive.
    for cr, cb, expect in [(133, 77, True), (173, 127, True), (132, 100, False), (174, 100, False),
                           (150, 76, False), (150, 128, False)]:
        assert skin_map(_rgb_from_ycrcb(150, cr, cb), config=SkinConfig())[0, 0] == expect, (cr, cb)


def test_light_and_dark_skin_tones_are_skin():
    for rgb in (SKIN_RGB, SKIN_DARK_RGB):
        assert skin_map(np.array([[rgb]], np.uint8), config=SkinConfig())[0, 0], rgb


def test_skin_is_restricted_to_the_foreground_and_cleaned():
    frame, truth = person_frame(dist_m=2.0)
    fg = extract_foreground(frame, config=CFG)
    skin = detect_skin(frame, fg, config=CFG)
    truth_skin = np.isin(truth, [PartLabel.HEAD, PartLabel.LEFT_LOWER_ARM, PartLabel.RIGHT_LOWER_ARM])
    # The beige floor is in the skin range but not the person's.
    assert skin_map(frame.rgb, config=CFG.skin)[truth == 0].mean() > 0.2
    assert not (skin & ~fg.mask).any()
    assert (skin & (truth == 0)).sum() < 0.01 * skin.sum()
    assert (skin & truth_skin).sum() > 0.8 * truth_skin.sum()  # hair is not skin: face + arms are


def test_isolated_skin_pixels_are_removed():
    rgb = np.zeros((480, 640, 3), np.uint8)
    rgb[:] = (40, 90, 160)
    rgb[100, 100] = SKIN_RGB  # a lone pixel
    rgb[200:230, 300:320] = SKIN_RGB  # a real patch
    frame = RGBDFrame(rgb, np.full((480, 640), 2.0, np.float32), 0.0, 0)
    fg = Foreground(np.ones((480, 640), bool), True)
    skin = detect_skin(frame, fg, config=CFG)
    assert not skin[100, 100]
    assert skin[200:230, 300:320].mean() > 0.95


def test_face_skin_model_drops_a_red_shirt_inside_the_chai_ngan_box_keeps_the_arm():
    from woz_console.perception.skin import face_skin_model, within_skin_model

    rng = np.random.default_rng(3)
    cfg = SkinConfig()
    # Face: skin chroma (Cr 142, Cb 118) with a little noise; shading changes Y, not chroma.
    face = np.stack([rng.integers(110, 170, 400), rng.normal(142, 3, 400), rng.normal(118, 2.5, 400)], 1)
    face_rgb = cv2.cvtColor(np.clip(face, 0, 255).astype(np.uint8)[None], cv2.COLOR_YCrCb2RGB)
    model = face_skin_model(face_rgb, np.ones(face_rgb.shape[:2], bool), config=cfg)
    assert model and abs(model[0] - 142) < 2 and abs(model[1] - 118) < 2
    arm = _rgb_from_ycrcb(90, 146, 117)  # the forearm, darker (shaded) but the same chroma
    shirt = _rgb_from_ycrcb(60, 168, 113)  # a shaded red shirt: inside Chai & Ngan (Cr <= 173)
    assert skin_map(shirt, config=cfg)[0, 0] and skin_map(arm, config=cfg)[0, 0]
    assert within_skin_model(arm, model, config=cfg)[0, 0]
    assert not within_skin_model(shirt, model, config=cfg)[0, 0]
    # Too few face pixels: no model (Chai & Ngan alone).
    assert face_skin_model(face_rgb, np.zeros(face_rgb.shape[:2], bool), config=cfg) == ()


def test_detect_skin_with_the_face_model_keeps_matching_skin_and_drops_the_rest():
    from woz_console.perception.skin import face_skin_model

    frame, _ = person_frame(dist_m=2.0)
    fg = extract_foreground(frame, config=CFG)
    plain = detect_skin(frame, fg, config=CFG)
    assert plain.any()
    own = face_skin_model(frame.rgb, plain, config=CFG.skin)  # the person's own skin chroma
    with_own = detect_skin(frame, fg, config=CFG, model=own)
    assert not (with_own & ~plain).any()  # the model only removes pixels
    assert with_own.sum() > 0.9 * plain.sum()
    # A model of some other chroma (Cr 160, Cb 90, tight): nothing of this person matches it.
    other = (160.0, 90.0, 1.0, 0.0, 1.0)
    assert not detect_skin(frame, fg, config=CFG, model=other).any()
