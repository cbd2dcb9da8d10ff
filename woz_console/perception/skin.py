"""Paper II-D-1, step 3: the Chai & Ngan (1999) YCbCr skin map, restricted to the foreground."""

from __future__ import annotations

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


def _rg(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(..., 3) uint8 RGB -> normalised chromaticity r = R/S, g = G/S and the sum S = R+G+B (float32)."""
    f = rgb.astype(np.float32)
    s = f.sum(axis=-1)
    inv = 1.0 / np.maximum(s, 1.0)
    return f[..., 0] * inv, f[..., 1] * inv, s


def face_skin_model(rgb: np.ndarray, face_mask: np.ndarray, *, config: SkinConfig) -> tuple[float, ...]:
    """The person's skin chromaticity from their face pixels: (median r, median g, inverse covariance a, b, c).

    Normalised rg (r = R/(R+G+B), g = G/(R+G+B); Yang & Waibel 1996, Yang, Lu & Waibel 1998
    "Skin-color modeling and adaptation"): shading scales R, G and B alike (before and after
    the camera's gamma), so r and g stay put across a lit and a shadowed side of one person's
    skin, while YCbCr's Cb-128 and Cr-128 scale with the light. A light shirt on dark skin (or
    a dark red one on light skin) whose Cb/Cr lie in the Chai & Ngan box has other r, g.
    face_mask: (H, W) bool skin pixels of the face (Table I Case 1). Returns () when too few.
    """
    ys, xs = np.nonzero(face_mask)
    if ys.size < config.face_model_min_px:
        return ()
    r, g, _ = _rg(rgb[ys, xs])
    p = np.stack([r, g], axis=1).astype(np.float64)
    mu = np.median(p, axis=0)  # median: robust to eyes, lips, hair at the face's rim
    floor = np.eye(2) * config.face_model_floor_rg ** 2
    inv = np.linalg.inv(np.cov(p.T) + floor)
    d = p - mu
    m2 = np.einsum("ni,ij,nj->n", d, inv, d)
    inner = p[m2 <= np.quantile(m2, config.face_model_keep)]
    if len(inner) > 10:
        inv = np.linalg.inv(np.cov(inner.T) + floor)
    return (float(mu[0]), float(mu[1]), float(inv[0, 0]), float(inv[0, 1]), float(inv[1, 1]))


def within_skin_model(rgb: np.ndarray, model: tuple[float, ...], *, config: SkinConfig) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (H, W) bool: within face_model_sigmas of the face's chromaticity."""
    return _within_model(rgb, model, config)


def _within_model(rgb: np.ndarray, model: tuple[float, ...], config: SkinConfig) -> np.ndarray:
    """Mahalanobis test against the face model, its covariance widened per pixel by the sensor's
    noise carried into r, g (sigma_r ~ noise_counts * sqrt(2) / S: a dark pixel's chromaticity is
    noisy, a bright one's is not)."""
    r, g, s = _rg(rgb)
    dr, dg = r - model[0], g - model[1]
    cov = np.linalg.inv(np.array([[model[2], model[3]], [model[3], model[4]]]))
    extra = (config.pixel_noise_counts * 1.4142 / np.maximum(s, 1.0)) ** 2
    a, b, c = cov[0, 0] + extra, cov[0, 1], cov[1, 1] + extra
    m2 = (c * dr * dr - 2.0 * b * dr * dg + a * dg * dg) / (a * c - b * b)
    return m2 <= config.face_model_sigmas ** 2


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
    face chromaticity (face_skin_model, Initialisation.skin_rg); pixels must then also match it.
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
    skin = _chai_ngan(ycrcb, config.skin) & fg[sl]
    if model:
        # Only the Chai & Ngan pixels need the model's test. A region's rim pixels mix skin
        # with what lies behind it and fail the model while still in the Chai & Ngan box: a
        # one-pixel ring of those around model pixels is kept (not more: a shirt in the box
        # touching the neck would come back).
        vs, us = np.nonzero(skin)
        own = np.zeros_like(skin)
        own[vs, us] = _within_model(frame.rgb[sl][vs, us], model, config.skin)
        ring = cv2.dilate(own.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        skin &= own | ring
    out[sl] = _clean(skin, config.skin) & fg[sl]
    return out
