"""skin: detect_skin's keyed table look-up (colour keys of a whole box in one pass) gives the pixel-gathering path's answers."""

from __future__ import annotations

import cv2
import numpy as np

from kinect_io.frames import RGBDFrame
from woz_console.perception import skin
from woz_console.perception.segmentation_config import SegmentationConfig, SkinConfig
from woz_console.perception.types import Foreground

SKIN = (0.45, 0.31, 9000.0, -3000.0, 12000.0)
SHIRT = (0.42, 0.32, 5000.0, 0.0, 6000.0)


def test_keys_of_an_rgba_image_are_the_colour_keys():
    rgb = np.random.default_rng(0).integers(0, 256, (37, 53, 3), dtype=np.uint8)
    keys = skin._keys_of(cv2.cvtColor(rgb, cv2.COLOR_RGB2RGBA)) & skin._KEY_MASK
    assert keys.shape == rgb.shape[:2]
    assert np.array_equal(keys.ravel().astype(np.intp), skin._colour_keys(rgb.reshape(-1, 3)))
    assert np.array_equal(skin._key_colours(keys.ravel()), rgb.reshape(-1, 3))


def test_keyed_answers_equal_the_gathered_ones_cold_and_warm():
    cfg = SkinConfig()
    rng = np.random.default_rng(7)
    for model in (SKIN, SKIN + SHIRT):
        skin._colour_answers.cache_clear()
        for rep in range(3):  # cold, then colours met before, with new ones each time
            base = np.array([150, 100, 80])
            rgb = np.clip(base + rng.normal(0, 30, size=(5000, 3)), 0, 255).astype(np.uint8)
            mean = np.clip(base + rng.normal(0, 12, size=(5000, 3)), 0, 255).astype(np.uint8)
            want = skin._within_model(rgb, model, cfg, mean if len(model) > 5 else None)  # no table
            assert 0 < want.sum() < want.size
            got = skin._within_model_keys(skin._colour_keys(rgb), skin._colour_keys(mean) if len(model) > 5 else None,
                                          model, cfg)
            assert np.array_equal(got, want), (model, rep)


def _scene(seed: int) -> tuple[RGBDFrame, Foreground]:
    """A frame of skin-like, shirt-like and random colours, and a foreground blob on it."""
    rng = np.random.default_rng(seed)
    H, W = 480, 640
    rgb = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
    rgb[100:300, 200:400] = np.clip(np.array([190, 130, 105]) + rng.normal(0, 18, (200, 200, 3)), 0, 255)
    rgb[300:420, 180:420] = np.clip(np.array([170, 120, 100]) + rng.normal(0, 10, (120, 240, 3)), 0, 255)
    mask = np.zeros((H, W), bool)
    mask[90:430, 170:430] = rng.random((340, 260)) < 0.97
    frame = RGBDFrame(rgb, np.full((H, W), 2.0, np.float32), 0.0, 0)
    return frame, Foreground(mask, True, "", 2.0, 1, None, ())


def test_detect_skin_remembered_equals_the_plain_path():
    cfg = SegmentationConfig()
    for seed in range(3):
        frame, fg = _scene(seed)
        model = skin.face_skin_model(frame.rgb, np.pad(np.ones((40, 40), bool), ((150, 290), (280, 320))), config=cfg.skin)
        clothes = skin.face_skin_model(frame.rgb, np.pad(np.ones((40, 40), bool), ((340, 100), (280, 320))), config=cfg.skin)
        for m in (model, skin.with_clothes_model(model, clothes)):
            skin._colour_answers.cache_clear()
            plain = skin.detect_skin(frame, fg, config=cfg, model=m, remember=False)
            for _ in range(2):  # cold and warm table
                got = skin.detect_skin(frame, fg, config=cfg, model=m, remember=True)
                assert np.array_equal(got, plain), seed
            assert 0 < plain.sum() < fg.mask.sum()
