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
    # Face: one skin albedo under shading 0.6-1.0 (R, G, B scale alike) plus sensor noise.
    skin = np.array([200.0, 140.0, 115.0])
    k = rng.uniform(0.6, 1.0, (400, 1))
    face_rgb = np.clip(skin * k + rng.normal(0, 2, (400, 3)), 0, 255).astype(np.uint8)[None]
    model = face_skin_model(face_rgb, np.ones(face_rgb.shape[:2], bool), config=cfg)
    r0, g0 = skin[0] / skin.sum(), skin[1] / skin.sum()
    assert model and abs(model[0] - r0) < 0.005 and abs(model[1] - g0) < 0.005
    arm = np.clip(skin * 0.45, 0, 255).astype(np.uint8)[None, None]  # a forearm in shadow: same albedo
    shirt = np.array([[[150, 70, 75]]], np.uint8)  # a dark red shirt: inside Chai & Ngan
    beige = np.array([[[170, 150, 120]]], np.uint8)  # a beige shirt: inside Chai & Ngan, less red
    assert skin_map(shirt, config=cfg)[0, 0] and skin_map(arm, config=cfg)[0, 0]
    assert within_skin_model(arm, model, config=cfg)[0, 0]
    assert not within_skin_model(shirt, model, config=cfg)[0, 0]
    assert not within_skin_model(beige, model, config=cfg)[0, 0]
    # The same shirt shaded darker stays out; the arm brighter stays in (chromaticity, not Cb/Cr).
    assert not within_skin_model((shirt * 0.6).astype(np.uint8), model, config=cfg)[0, 0]
    assert within_skin_model(np.clip(skin * 1.1, 0, 255).astype(np.uint8)[None, None], model, config=cfg)[0, 0]
    # Too few face pixels: no model (Chai & Ngan alone).
    assert face_skin_model(face_rgb, np.zeros(face_rgb.shape[:2], bool), config=cfg) == ()


def test_face_model_eyes_and_lips_do_not_widen_it():
    from woz_console.perception.skin import face_skin_model, within_skin_model

    rng = np.random.default_rng(5)
    cfg = SkinConfig()
    skin = np.array([120.0, 75.0, 60.0])  # a darker skin tone
    k = rng.uniform(0.7, 1.0, (500, 1))
    face = skin * k + rng.normal(0, 2, (500, 3))
    face[:40] = (30, 25, 25)  # eyes, brows
    face[40:60] = (170, 60, 70)  # lips
    face_rgb = np.clip(face, 0, 255).astype(np.uint8)[None]
    model = face_skin_model(face_rgb, np.ones(face_rgb.shape[:2], bool), config=cfg)
    light_shirt = np.array([[[235, 205, 195]]], np.uint8)  # a pale pink shirt on dark skin
    assert skin_map(light_shirt, config=cfg)[0, 0]
    assert not within_skin_model(light_shirt, model, config=cfg)[0, 0]
    assert within_skin_model(np.clip(skin * 0.8, 0, 255).astype(np.uint8)[None, None], model, config=cfg)[0, 0]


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
    # A model of some other chromaticity (r 0.30, g 0.40: greenish, tight): nothing of this person matches it.
    other = (0.30, 0.40, 1e5, 0.0, 1e5)
    assert not detect_skin(frame, fg, config=CFG, model=other).any()


def _within_model_plain(rgb, model, cfg):
    """The face-model test as first written (float arithmetic in numpy's default order)."""
    f = rgb.astype(np.float32)
    s = f.sum(axis=-1)
    inv = 1.0 / np.maximum(s, 1.0)
    r, g = f[..., 0] * inv, f[..., 1] * inv
    dr, dg = r - model[0], g - model[1]
    cov = np.linalg.inv(np.array([[model[2], model[3]], [model[3], model[4]]]))
    extra = (cfg.pixel_noise_counts * 1.4142 / np.maximum(s, 1.0)) ** 2
    a, b, c = cov[0, 0] + extra, cov[0, 1], cov[1, 1] + extra
    m2 = (c * dr * dr - 2.0 * b * dr * dg + a * dg * dg) / (a * c - b * b)
    return m2 <= cfg.face_model_sigmas ** 2


def test_face_model_test_is_its_plain_formula_to_the_bit():
    from woz_console.perception.skin import face_skin_model, within_skin_model

    rng = np.random.default_rng(11)
    cfg = SkinConfig()
    skin = np.array([190.0, 130.0, 105.0])
    face = np.clip(skin * rng.uniform(0.5, 1.0, (500, 1)) + rng.normal(0, 3, (500, 3)), 0, 255).astype(np.uint8)[None]
    model = face_skin_model(face, np.ones(face.shape[:2], bool), config=cfg)
    # every kind of pixel: near the model (the decision boundary), dark, black, saturated
    near = np.clip(skin * rng.uniform(0.05, 1.3, (4000, 1)) + rng.normal(0, 12, (4000, 3)), 0, 255)
    rgb = np.concatenate([near, rng.integers(0, 256, (4000, 3)), [[0, 0, 0], [255, 255, 255]]]).astype(np.uint8)
    got = within_skin_model(rgb[None], model, config=cfg)[0]
    want = _within_model_plain(rgb[None], model, cfg)[0]
    assert 0.05 < want.mean() < 0.95  # the sample straddles the boundary
    assert np.array_equal(got, want)


def test_detect_skin_is_map_and_foreground_cleaned_as_plain_numpy():
    import cv2 as _cv2

    frame, _ = person_frame(dist_m=2.0)
    fg = extract_foreground(frame, config=CFG)
    got = detect_skin(frame, fg, config=CFG)
    # plain: on the person's box, Chai & Ngan AND foreground, opened, closed, AND foreground
    (b,) = fg.person_boxes
    sl = (slice(b.y0, b.y1), slice(b.x0, b.x1))
    m = (skin_map(frame.rgb[sl], config=CFG.skin) & fg.mask[sl]).astype(np.uint8)
    k = CFG.skin
    if k.open_px > 1:
        m = _cv2.morphologyEx(m, _cv2.MORPH_OPEN, np.ones((k.open_px, k.open_px), np.uint8))
    if k.close_px > 1:
        m = _cv2.morphologyEx(m, _cv2.MORPH_CLOSE, np.ones((k.close_px, k.close_px), np.uint8))
    want = np.zeros_like(fg.mask)
    want[sl] = (m > 0) & fg.mask[sl]
    assert got.dtype == bool and got.any()
    assert np.array_equal(got, want)


def test_a_clothes_model_separates_a_shirt_within_the_face_models_spread():
    # Beige shirt vs the face: r equal, g 0.012 higher (tuning seed 17 person 2 measures 0.315 vs
    # 0.327): within the face model's 3 sigma, so the face model alone calls the shirt skin.
    from woz_console.perception.skin import face_skin_model, with_clothes_model, within_skin_model

    rng = np.random.default_rng(3)
    cfg = SkinConfig()

    def patch(r, g, s, shade):  # 40 x 40 px of chromaticity (r, g), brightness s, shaded, 3-count noise
        base = s * np.array([r, g, 1.0 - r - g])
        img = base * rng.uniform(*shade, (40, 40, 1)).repeat(3, axis=2) + rng.normal(0, 3, (40, 40, 3))
        return np.clip(img, 0, 255).astype(np.uint8)

    face = patch(0.400, 0.315, 360, (0.85, 1.0))
    shirt = patch(0.402, 0.327, 450, (0.85, 1.0))
    full = np.ones(face.shape[:2], bool)
    skin_model = face_skin_model(face, full, config=cfg)
    clothes = face_skin_model(shirt, full, config=cfg)
    assert within_skin_model(shirt, skin_model, config=cfg).mean() > 0.9  # the failure it fixes
    both = with_clothes_model(skin_model, clothes)
    assert len(both) == 10 and both[:5] == skin_model
    assert within_skin_model(shirt, both, config=cfg).mean() < 0.05
    assert within_skin_model(face, both, config=cfg).mean() > 0.9
    # other arm skin of the person, shaded (r, g unchanged), still skin
    assert within_skin_model(patch(0.400, 0.315, 300, (0.7, 1.0)), both, config=cfg).mean() > 0.9
    # detect_skin applies it: a face above a shirt, one foreground
    img = np.zeros((480, 640, 3), np.uint8)
    img[200:240, 300:340], img[240:280, 300:340] = face, shirt
    fg_mask = np.zeros((480, 640), bool)
    fg_mask[200:280, 300:340] = True
    frame = RGBDFrame(img, np.full((480, 640), 2.0, np.float32), 0.0, 0)
    fg = Foreground(fg_mask, True)
    got = detect_skin(frame, fg, config=CFG, model=both)
    assert got[202:238, 302:338].mean() > 0.9 and got[244:280, 300:340].mean() < 0.02
    assert detect_skin(frame, fg, config=CFG, model=skin_model)[244:278, 302:338].mean() > 0.9
    assert with_clothes_model(skin_model, ()) == skin_model
