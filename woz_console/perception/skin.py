"""Paper II-D-1, step 3: the Chai & Ngan (1999) YCbCr skin map, restricted to the foreground."""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

from kinect_io.frames import RGBDFrame
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig, SkinConfig
from woz_console.perception.types import Box, Foreground


def _ycrcb(rgb: np.ndarray) -> np.ndarray:
    # OpenCV's COLOR_RGB2YCrCb gives the channels in Y, Cr, Cb order (not Y, Cb, Cr).
    return cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2YCrCb)


def _chai_ngan(ycrcb: np.ndarray, config: SkinConfig) -> np.ndarray:
    lo = np.array([0, config.cr_min, config.cb_min], np.uint8)
    hi = np.array([255, config.cr_max, config.cb_max], np.uint8)
    return cv2.inRange(ycrcb, lo, hi) > 0


def skin_map(rgb: np.ndarray, *, config: SkinConfig) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (H, W) bool: Cb in [cb_min, cb_max] and Cr in [cr_min, cr_max]."""
    return _chai_ngan(_ycrcb(rgb), config)


def _clean(mask: np.ndarray, config: SkinConfig) -> np.ndarray:
    m = mask.astype(np.uint8)
    if config.open_px > 1:
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((config.open_px, config.open_px), np.uint8))
    if config.close_px > 1:
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, np.ones((config.close_px, config.close_px), np.uint8))
    return m > 0


def face_skin_model(rgb: np.ndarray, face_mask: np.ndarray, *, config: SkinConfig) -> tuple[float, ...]:
    """The person's skin chroma from their face pixels: (mean Cr, mean Cb, inverse covariance a, b, c).

    face_mask: (H, W) bool skin pixels of the face (Table I Case 1). Returns () when too few.
    """
    ys, xs = np.nonzero(face_mask)
    if ys.size < config.face_model_min_px:
        return ()
    ycrcb = cv2.cvtColor(np.ascontiguousarray(rgb[ys.min():ys.max() + 1, xs.min():xs.max() + 1]),
                         cv2.COLOR_RGB2YCrCb)
    p = ycrcb[ys - ys.min(), xs - xs.min()][:, 1:].astype(np.float64)
    mu = np.median(p, axis=0)  # median: robust to eyes, lips, hair at the face's rim
    cov = np.cov(p.T) + np.eye(2) * config.face_model_floor ** 2
    inv = np.linalg.inv(cov)
    return (float(mu[0]), float(mu[1]), float(inv[0, 0]), float(inv[0, 1]), float(inv[1, 1]))


def within_skin_model(rgb: np.ndarray, model: tuple[float, ...], *, config: SkinConfig) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (H, W) bool: within face_model_sigmas of the face's chroma."""
    return _within_model(_ycrcb(rgb), model, config)


def _within_model(ycrcb: np.ndarray, model: tuple[float, ...], config: SkinConfig) -> np.ndarray:
    dr = ycrcb[..., 1].astype(np.float32) - model[0]
    db = ycrcb[..., 2].astype(np.float32) - model[1]
    m2 = model[2] * dr * dr + 2.0 * model[3] * dr * db + model[4] * db * db
    return m2 <= config.face_model_sigmas ** 2


@lru_cache(maxsize=16)
def _skin_table(config: SkinConfig, model: tuple[float, ...]) -> np.ndarray:
    """(65536,) bool, index Cr * 256 + Cb: the Chai & Ngan box AND the face model.

    Both tests depend on (Cr, Cb) alone, so one table of all 65536 pairs (built once per
    person's model) replaces the per-pixel arithmetic: the same answers, ~0.4 ms less a frame.
    """
    cr, cb = np.meshgrid(np.arange(256), np.arange(256), indexing="ij")
    ycrcb = np.stack([np.zeros_like(cr), cr, cb], axis=-1).astype(np.uint8)
    table = _chai_ngan(ycrcb, config) & _within_model(ycrcb, model, config)
    table.flags.writeable = False
    return table.ravel()


def _mask_box(foreground: Foreground) -> Box | None:
    """The foreground mask's bounding box: the union of extract_foreground's person boxes (each
    the bounding rectangle of its share of the mask), else measured on the mask."""
    boxes = [b for b in foreground.person_boxes if b.x1 > b.x0 and b.y1 > b.y0]
    if boxes:
        return Box(min(b.x0 for b in boxes), min(b.y0 for b in boxes),
                   max(b.x1 for b in boxes), max(b.y1 for b in boxes))
    x, y, w, h = cv2.boundingRect(foreground.mask.astype(np.uint8))
    return Box(x, y, x + w, y + h) if w > 0 and h > 0 else None


def detect_skin(frame: RGBDFrame, foreground: Foreground, *,
                config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG, box: Box | None = None,
                model: tuple[float, ...] = ()) -> np.ndarray:
    """Skin pixels of the person: Chai & Ngan map AND foreground, lightly cleaned.

    Works on the foreground's bounding box only (or ``box`` when given). ``model``: the person's
    face chroma (face_skin_model, Initialisation.skin_crcb); pixels must then also match it.
    Returns (H, W) bool.
    """
    H, W = frame.depth_m.shape
    out = np.zeros((H, W), bool)
    fg = foreground.mask
    if box is None:
        box = _mask_box(foreground)
        if box is None:
            return out
    sl = (slice(box.y0, box.y1), slice(box.x0, box.x1))
    ycrcb = _ycrcb(frame.rgb[sl])
    if model:
        index = ycrcb[..., 1].astype(np.uint16)
        index <<= 8
        index |= ycrcb[..., 2]
        skin = _skin_table(config.skin, tuple(float(v) for v in model))[index]
    else:
        skin = _chai_ngan(ycrcb, config.skin)
    skin &= fg[sl]
    out[sl] = _clean(skin, config.skin) & fg[sl]
    return out
