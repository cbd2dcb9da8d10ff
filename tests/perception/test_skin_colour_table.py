"""skin: the per-colour answer table gives the tests' own answers, cold and warm, pixel and mean colours."""

from __future__ import annotations

import numpy as np

from woz_console.perception import skin
from woz_console.perception.segmentation_config import SkinConfig

SKIN = (0.45, 0.31, 9000.0, -3000.0, 12000.0)
SHIRT = (0.42, 0.32, 5000.0, 0.0, 6000.0)


def _direct(rgb: np.ndarray, model: tuple, cfg: SkinConfig, mean: np.ndarray | None) -> np.ndarray:
    """The two tests computed per pixel, without the table."""
    ok = skin._face_test(rgb, model, cfg)
    if len(model) >= 2 * skin.MODEL_LEN:
        src = mean if mean is not None else rgb
        idx = np.flatnonzero(ok)
        ok[idx] = skin._garments_test(np.take(src, idx, axis=0), model, cfg)
    return ok


def test_table_answers_equal_the_tests_cold_and_warm():
    cfg = SkinConfig()
    model = SKIN + SHIRT
    rng = np.random.default_rng(3)
    skin._colour_answers.cache_clear()
    for rep in range(3):  # the same colours met again (warm), and new ones
        base = np.array([150, 100, 80])
        rgb = np.clip(base + rng.normal(0, 30, size=(20000, 3)), 0, 255).astype(np.uint8)
        mean = np.clip(base + rng.normal(0, 12, size=(20000, 3)), 0, 255).astype(np.uint8)
        want = _direct(rgb, model, cfg, mean)
        assert 0 < want.sum() < want.size  # both answers occur
        assert np.array_equal(skin._within_model(rgb, model, cfg, mean, remember=True), want)
        # a colour met as a pixel is asked again as a mean (and the face model alone)
        assert np.array_equal(skin._within_model(mean, model, cfg, rgb, remember=True), _direct(mean, model, cfg, rgb))
        assert np.array_equal(skin._within_model(rgb, SKIN, cfg, remember=True), skin._face_test(rgb, SKIN, cfg))
    # the answers were kept: every colour met has its face answer known
    table = skin._colour_answers(model, float(cfg.face_model_sigmas), float(cfg.pixel_noise_counts))
    keys = skin._colour_keys(rgb)
    assert np.all(table.take(keys) & skin._FACE_KNOWN)


def test_tables_are_per_model_and_per_threshold():
    rng = np.random.default_rng(4)
    rgb = rng.integers(40, 220, size=(30000, 3), dtype=np.uint8)
    loose, tight = SkinConfig(face_model_sigmas=4.0), SkinConfig(face_model_sigmas=1.0)
    a = skin._within_model(rgb, SKIN, loose, remember=True)
    b = skin._within_model(rgb, SKIN, tight, remember=True)
    assert np.array_equal(a, skin._face_test(rgb, SKIN, loose))
    assert np.array_equal(b, skin._face_test(rgb, SKIN, tight))
    assert a.sum() > b.sum()
    other = (0.40, 0.33) + SKIN[2:]
    assert np.array_equal(skin._within_model(rgb, other, loose, remember=True), skin._face_test(rgb, other, loose))


def test_lookup_tables_of_the_sum_are_the_per_pixel_numbers():
    s = np.arange(766, dtype=np.float32)
    assert np.array_equal(skin._INV_S, 1.0 / np.maximum(s, 1.0))
    rgb = np.random.default_rng(5).integers(0, 256, size=(5000, 3), dtype=np.uint8)
    r, g, ssum = skin._rg(rgb)
    s32 = rgb[:, 0].astype(np.float32) + rgb[:, 1] + rgb[:, 2]
    inv = 1.0 / np.maximum(s32, 1.0)
    assert np.array_equal(r, rgb[:, 0] * inv) and np.array_equal(g, rgb[:, 1] * inv)
    assert np.array_equal(ssum, s32)
