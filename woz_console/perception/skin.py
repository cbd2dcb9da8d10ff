"""Paper II-D-1, step 3: the Chai & Ngan (1999) YCbCr skin map, restricted to the foreground."""

from __future__ import annotations

import cv2
import numpy as np

from kinect_io.frames import RGBDFrame
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig, SkinConfig
from woz_console.perception.types import Box, Foreground


def skin_map(rgb: np.ndarray, *, config: SkinConfig) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (H, W) bool: Cb in [cb_min, cb_max] and Cr in [cr_min, cr_max].

    OpenCV's COLOR_RGB2YCrCb gives the channels in Y, Cr, Cb order (not Y, Cb, Cr).
    """
    ycrcb = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2YCrCb)
    lo = np.array([0, config.cr_min, config.cb_min], np.uint8)
    hi = np.array([255, config.cr_max, config.cb_max], np.uint8)
    return cv2.inRange(ycrcb, lo, hi) > 0


def _clean(mask: np.ndarray, config: SkinConfig) -> np.ndarray:
    m = mask.astype(np.uint8)
    if config.open_px > 1:
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((config.open_px, config.open_px), np.uint8))
    if config.close_px > 1:
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, np.ones((config.close_px, config.close_px), np.uint8))
    return m > 0


def detect_skin(frame: RGBDFrame, foreground: Foreground, *,
                config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG, box: Box | None = None) -> np.ndarray:
    """Skin pixels of the person: Chai & Ngan map AND foreground, lightly cleaned.

    Works on the foreground's bounding box only (or ``box`` when given).
    Returns (H, W) bool.
    """
    H, W = frame.depth_m.shape
    out = np.zeros((H, W), bool)
    fg = foreground.mask
    if box is None:
        x, y, w, h = cv2.boundingRect(fg.astype(np.uint8))
        if w == 0 or h == 0:
            return out
        box = Box(x, y, x + w, y + h)
    sl = (slice(box.y0, box.y1), slice(box.x0, box.x1))
    skin = skin_map(frame.rgb[sl], config=config.skin) & fg[sl]
    out[sl] = _clean(skin, config.skin) & fg[sl]
    return out
