"""skin: the clean-up's three passes give cv2's opening then closing, at any size and at the borders."""

from __future__ import annotations

import cv2
import numpy as np

from woz_console.perception import skin
from woz_console.perception.segmentation_config import SkinConfig


def test_clean_is_the_opening_then_the_closing():
    rng = np.random.default_rng(0)
    for o, c in ((3, 3), (3, 5), (5, 3), (1, 3), (3, 1), (4, 3), (2, 2), (1, 1)):
        cfg = SkinConfig(open_px=o, close_px=c)
        for _ in range(40):
            h, w = (int(v) for v in rng.integers(1, 90, 2))
            m = (rng.random((h, w)) < rng.uniform(0.2, 0.9)).astype(np.uint8)
            want = m
            if o > 1:
                want = cv2.morphologyEx(want, cv2.MORPH_OPEN, np.ones((o, o), np.uint8))
            if c > 1:
                want = cv2.morphologyEx(want, cv2.MORPH_CLOSE, np.ones((c, c), np.uint8))
            got = skin._clean_u8(m, cfg)
            assert got.dtype == np.uint8 and np.array_equal(got, want), (o, c, h, w)
