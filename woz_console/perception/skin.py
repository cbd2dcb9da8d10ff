"""Paper II-D-1, step 3: the Chai & Ngan (1999) YCbCr skin map, restricted to the foreground."""

from __future__ import annotations

import functools

import cv2
import numpy as np

from kinect_io.frames import RGBDFrame
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig, SkinConfig
from woz_console.perception.types import Box, Foreground


def _ycrcb(rgb: np.ndarray) -> np.ndarray:
    # OpenCV's COLOR_RGB2YCrCb gives the channels in Y, Cr, Cb order (not Y, Cb, Cr).
    return cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2YCrCb)


def _chai_ngan_u8(ycrcb: np.ndarray, config: SkinConfig) -> np.ndarray:
    """Chai & Ngan's box as cv2.inRange gives it: (H, W) uint8 0/255."""
    lo = np.array([0, config.cr_min, config.cb_min], np.uint8)
    hi = np.array([255, config.cr_max, config.cb_max], np.uint8)
    return cv2.inRange(ycrcb, lo, hi)


def _chai_ngan(ycrcb: np.ndarray, config: SkinConfig) -> np.ndarray:
    return _chai_ngan_u8(ycrcb, config) > 0


def skin_map(rgb: np.ndarray, *, config: SkinConfig) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (H, W) bool: Cb in [cb_min, cb_max] and Cr in [cr_min, cr_max]."""
    return _chai_ngan(_ycrcb(rgb), config)


_KERNEL_3X3 = np.ones((3, 3), np.uint8)


def _clean_u8(mask: np.ndarray, config: SkinConfig) -> np.ndarray:
    """(H, W) 0/1 uint8 mask -> opened by open_px, then closed by close_px (0/1 uint8)."""
    o, c = config.open_px, config.close_px
    if o > 1 and c > 1 and o % 2 == 1 and c % 2 == 1:
        # open then close = erode(o), dilate(o), dilate(c), erode(c); the two dilations by
        # centred squares are one by a square of side o + c - 1 (cv2 ignores the pixels beyond
        # the border in each, so also there): three passes instead of four, the same mask
        m = cv2.erode(mask, np.ones((o, o), np.uint8))
        m = cv2.dilate(m, np.ones((o + c - 1, o + c - 1), np.uint8))
        return cv2.erode(m, np.ones((c, c), np.uint8))
    m = mask
    if config.open_px > 1:
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((config.open_px, config.open_px), np.uint8))
    if config.close_px > 1:
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, np.ones((config.close_px, config.close_px), np.uint8))
    return m


_S_MAX = 3 * 255  # the largest R+G+B
# 1 / max(S, 1) in float32 for every integer sum S (the same numbers as dividing per pixel)
_INV_S = (1.0 / np.maximum(np.arange(_S_MAX + 1, dtype=np.float32), 1.0)).astype(np.float32)


def _rg(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(..., 3) uint8 RGB -> normalised chromaticity r = R/S, g = G/S (float32) and the sum
    S = R+G+B (intp: it indexes the per-sum tables _INV_S and _m2_tables)."""
    # (three integer adds instead of a reduction over the short last axis, ~5x dearer; S takes
    # only 766 values, so 1/S is looked up; uint8 x float32 is formed in float32)
    s = rgb[..., 0].astype(np.intp)
    s += rgb[..., 1]
    s += rgb[..., 2]
    inv = _INV_S.take(s)
    return rgb[..., 0] * inv, rgb[..., 1] * inv, s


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


def with_clothes_model(skin_model: tuple[float, ...], *clothes_models: tuple[float, ...]) -> tuple[float, ...]:
    """One model tuple (Initialisation.skin_rg) holding the person's skin AND their clothes.

    Each is a face_skin_model tuple (5 floats): the result has 5 + 5 k floats, the skin's
    first. A pixel is then skin only if it also lies nearer (Mahalanobis) the skin's
    chromaticity than every garment's (a per-person test: a beige shirt, or brown trousers
    whose noisy pixels stray into the skin's spread). Empty garment models are left out.
    """
    if len(skin_model) != MODEL_LEN:
        return tuple(skin_model)
    out = tuple(skin_model)
    for c in clothes_models:
        if len(c) == MODEL_LEN:
            out += tuple(c)
    return out


MODEL_LEN = 5  # floats of one face_skin_model


def within_skin_model(rgb: np.ndarray, model: tuple[float, ...], *, config: SkinConfig) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (H, W) bool: within face_model_sigmas of the face's chromaticity
    (and, with clothes models, nearer the skin than every garment)."""
    mean = _local_mean(rgb, config) if len(model) >= 2 * MODEL_LEN else None
    return _within_model(rgb, model, config, mean)


def _local_mean(rgb: np.ndarray, config: SkinConfig) -> np.ndarray:
    """Each pixel's clothes_mean_px x clothes_mean_px mean colour (uint8, edges replicated)."""
    k = max(1, int(config.clothes_mean_px))
    return cv2.blur(np.ascontiguousarray(rgb), (k, k), borderType=cv2.BORDER_REPLICATE) if k > 1 else rgb


@functools.lru_cache(maxsize=8)
def _model_cov(model: tuple[float, ...]) -> np.ndarray:
    """The face model's covariance (its stored inverse inverted), once per model."""
    return np.linalg.inv(np.array([[model[2], model[3]], [model[3], model[4]]]))


def _m2(rgb: np.ndarray, model: tuple[float, ...], config: SkinConfig) -> np.ndarray:
    """Squared Mahalanobis distance of each pixel's r, g from one model, its covariance widened
    per pixel by the sensor's noise carried into r, g (sigma_r ~ noise_counts * sqrt(2) / S: a
    dark pixel's chromaticity is noisy, a bright one's is not)."""
    return _m2_rgs(*_rg(rgb), model, config)


@functools.lru_cache(maxsize=8)
def _m2_tables(model: tuple[float, ...], noise_counts: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Per R+G+B sum S (0 ... 765): the widened covariance's a = cov_00 + extra(S) and
    c = cov_11 + extra(S) and the determinant a c - b b (float64), and b, where extra(S) =
    (noise_counts * sqrt(2) / max(S, 1))^2 in float32 -- what _m2_rgs formed per pixel from
    the pixel's S, formed once per model for every S."""
    cov = _model_cov(model)
    s = np.arange(_S_MAX + 1, dtype=np.float32)
    extra = (noise_counts * 1.4142 / np.maximum(s, 1.0)) ** 2
    a, b, c = cov[0, 0] + extra, cov[0, 1], cov[1, 1] + extra
    det = np.multiply(a, c)
    det -= b * b
    return a, c, det, b


def _m2_rgs(r: np.ndarray, g: np.ndarray, s: np.ndarray, model: tuple[float, ...],
            config: SkinConfig) -> np.ndarray:
    """_m2 from the pixels' r, g and R+G+B (_rg), so several models share one conversion."""
    dr, dg = r - model[0], g - model[1]
    a_s, c_s, det_s, b = _m2_tables(tuple(model[:MODEL_LEN]), float(config.pixel_noise_counts))
    # m2 = (c dr dr - 2 b dr dg + a dg dg) / (a c - b b), each product in float64 in that order,
    # in place (the plain expression's dozen float64 temporaries cost more than its arithmetic);
    # a, c and the determinant depend on the pixel only through S: looked up
    dr, dg = dr.astype(np.float64), dg.astype(np.float64)
    m2 = np.multiply(c_s.take(s), dr)
    m2 *= dr
    t = np.multiply(2.0 * b, dr)
    t *= dg
    m2 -= t
    np.multiply(a_s.take(s), dg, out=t)
    t *= dg
    m2 += t
    m2 /= det_s.take(s)
    return m2


def _face_test(rgb: np.ndarray, model: tuple[float, ...], config: SkinConfig) -> np.ndarray:
    """(..., 3) RGB -> within face_model_sigmas of the skin's chromaticity (the face model)."""
    return _m2(rgb, model[:MODEL_LEN], config) <= config.face_model_sigmas ** 2


def _garments_test(rgb: np.ndarray, model: tuple[float, ...], config: SkinConfig) -> np.ndarray:
    """(n, 3) RGB -> nearer (Mahalanobis) the skin's chromaticity than every garment's."""
    rgs = _rg(rgb)
    own = _m2_rgs(*rgs, model[:MODEL_LEN], config)
    keep = np.ones(len(rgb), bool)
    for k in range(MODEL_LEN, len(model) - MODEL_LEN + 1, MODEL_LEN):
        keep &= own < _m2_rgs(*rgs, model[k:k + MODEL_LEN], config)
    return keep


# Both tests are functions of a colour alone (R, G, B), and a tracked person's skin and clothes
# under one light show the same few ten thousand colours frame after frame: detect_skin keeps
# each colour's answers per model, in a table over the 2^24 colours, and computes only colours
# not met before. A table is 16 MB (resident: numpy asks for huge pages for it); one is kept for
# the tracked person's model, two at most.
_FACE_KNOWN, _FACE_YES, _GARMENTS_KNOWN, _GARMENTS_YES = 1, 2, 4, 8


@functools.lru_cache(maxsize=2)
def _colour_answers(model: tuple[float, ...], face_model_sigmas: float, pixel_noise_counts: float) -> np.ndarray:
    """The per-colour answer table of one model (bits _FACE_* and _GARMENTS_*), all unknown."""
    return np.zeros(1 << 24, np.uint8)


def _colour_keys(rgb: np.ndarray) -> np.ndarray:
    """(n, 3) uint8 RGB -> (n,) B << 16 | G << 8 | R (the bytes R, G, B, 0 read as a
    little-endian uint32: _keys_of an RGBA image gives them, masked by _KEY_MASK)."""
    key = rgb[:, 2].astype(np.intp)
    key <<= 8
    key |= rgb[:, 1]
    key <<= 8
    key |= rgb[:, 0]
    return key


_LITTLE_ENDIAN = bool(np.little_endian)
_KEY_MASK = np.uint32(0xFFFFFF)


def _keys_of(rgba: np.ndarray) -> np.ndarray:
    """(h, w, 4) contiguous uint8 -> (h, w) uint32 (the 4 bytes of each pixel, little-endian)."""
    return rgba.view(np.uint32)[..., 0]


def _key_colours(keys: np.ndarray) -> np.ndarray:
    """(n,) _colour_keys -> (n, 3) uint8 RGB."""
    out = np.empty((keys.size, 3), np.uint8)
    out[:, 0] = keys & 255
    out[:, 1] = (keys >> 8) & 255
    out[:, 2] = (keys >> 16) & 255
    return out


def _remembered(table: np.ndarray, keys: np.ndarray, known: int, yes: int, test) -> np.ndarray:
    """(n,) _colour_keys -> test(their (n, 3) uint8 RGB), from the table where the colour was met
    before (and the colours met now for the first time stored; their colours read back from the keys)."""
    v = table.take(keys)
    miss = np.flatnonzero((v & known) == 0)
    if miss.size:
        ans = test(_key_colours(keys.take(miss)))
        # (a colour met twice in the batch gets the same answer twice; the other test's bits
        # read with v are kept)
        new = v.take(miss) | np.where(ans, known | yes, known).astype(np.uint8)
        table[keys.take(miss)] = new
        v[miss] = new
    return (v & yes) != 0


def _within_model(rgb: np.ndarray, model: tuple[float, ...], config: SkinConfig,
                  mean_rgb: np.ndarray | None = None, *, remember: bool = False) -> np.ndarray:
    """Mahalanobis test against the face model; with clothes models (with_clothes_model), the
    pixels' local mean colours (mean_rgb, same shape as rgb) must also lie nearer the skin than
    each garment: a single pixel's chromaticity noise (~0.006 at mid brightness) is of the order of
    a beige shirt's distance from the skin (~0.012 in g), a 3 x 3 mean's is a third of it.

    remember: answers kept per colour for this model (_colour_answers): for a model used frame
    after frame (detect_skin's), not for one made and used once (the initialisation's)."""
    model = tuple(model)
    if (remember and rgb.dtype == np.uint8 and rgb.shape[-1] == 3
            and (mean_rgb is None or mean_rgb.dtype == np.uint8)):
        mean_keys = None if mean_rgb is None else _colour_keys(mean_rgb.reshape(-1, 3))
        return _within_model_keys(_colour_keys(rgb.reshape(-1, 3)), mean_keys, model,
                                  config).reshape(rgb.shape[:-1])
    ok = _face_test(rgb, model, config)  # (no table: not 8-bit colours, or a model used once)
    if len(model) >= 2 * MODEL_LEN:
        # (only the pixels that passed need the garments' test)
        src = (mean_rgb if mean_rgb is not None else rgb).reshape(-1, 3)
        flat = ok.reshape(-1)
        idx = np.flatnonzero(flat)
        flat[idx] = _garments_test(np.take(src, idx, axis=0), model, config)
        ok = flat.reshape(ok.shape)
    return ok


def _within_model_keys(keys: np.ndarray, mean_keys: np.ndarray | None, model: tuple[float, ...],
                       config: SkinConfig) -> np.ndarray:
    """_within_model's remembered answers (its table path) from the pixels' colour keys
    (_colour_keys of rgb and of mean_rgb; mean_keys None: the garments' test, if the model has
    one, on the pixels' own colours). detect_skin forms the keys for a whole box at once."""
    model = tuple(model)
    table = _colour_answers(model, float(config.face_model_sigmas), float(config.pixel_noise_counts))
    ok = _remembered(table, keys, _FACE_KNOWN, _FACE_YES, lambda px: _face_test(px, model, config))
    if len(model) >= 2 * MODEL_LEN:
        idx = np.flatnonzero(ok)
        src = mean_keys if mean_keys is not None else keys
        ok[idx] = _remembered(table, src.take(idx), _GARMENTS_KNOWN, _GARMENTS_YES,
                              lambda p: _garments_test(p, model, config))
    return ok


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
                model: tuple[float, ...] = (), remember: bool = False) -> np.ndarray:
    """Skin pixels of the person: Chai & Ngan map AND foreground, lightly cleaned.

    Works on the foreground's bounding box only (or ``box`` when given). ``model``: the person's
    face chromaticity (face_skin_model, Initialisation.skin_rg); pixels must then also match it.
    remember: keep the model's answers per colour (_within_model; for the tracked person's
    model, used frame after frame). Returns (H, W) bool.
    """
    H, W = frame.depth_m.shape
    out = np.zeros((H, W), bool)
    fg = foreground.mask
    if box is None:
        box = _mask_box(foreground)
        if box is None:
            return out
    sl = (slice(box.y0, box.y1), slice(box.x0, box.x1))
    rgb = np.ascontiguousarray(frame.rgb[sl])  # one copy of the box, for the map and the model
    fg_u8 = fg[sl].view(np.uint8) if fg.dtype == bool else (fg[sl] != 0).view(np.uint8)
    # (Chai & Ngan's 0/255 AND the foreground's 0/1: 0/1 uint8, seen as bool)
    skin = cv2.bitwise_and(_chai_ngan_u8(_ycrcb(rgb), config.skin), fg_u8).view(bool)
    if model:
        # Only the Chai & Ngan pixels need the model's test. A region's rim pixels mix skin
        # with what lies behind it and fail the model while still in the Chai & Ngan box: a
        # one-pixel ring of those around model pixels is kept (not more: a shirt in the box
        # touching the neck would come back).
        idx = np.flatnonzero(skin)
        own = np.zeros(skin.shape, np.uint8)
        garments = len(model) >= 2 * MODEL_LEN  # the skin-vs-clothes test on 3 x 3 means
        if remember and _LITTLE_ENDIAN:
            # (the table looked up by the colours' keys, formed for the whole box in one pass
            # -- RGBA's bytes, alpha 255, read as uint32 -- and masked on the pixels taken: no
            # gathering of 3-byte rows; the 3 x 3 means of RGBA are those of RGB, alpha 255)
            rgba = cv2.cvtColor(rgb, cv2.COLOR_RGB2RGBA)
            px_keys = _keys_of(rgba).ravel().take(idx)
            px_keys &= _KEY_MASK
            mean_keys = None
            if garments:
                mean_keys = _keys_of(_local_mean(rgba, config.skin)).ravel().take(idx)
                mean_keys &= _KEY_MASK
            own.ravel()[idx] = _within_model_keys(px_keys, mean_keys, model, config.skin)
        else:
            # (np.take: ~5x cheaper than fancy indexing for rows of 3 bytes)
            mean = np.take(_local_mean(rgb, config.skin).reshape(-1, 3), idx, axis=0) if garments else None
            own.ravel()[idx] = _within_model(np.take(rgb.reshape(-1, 3), idx, axis=0), model, config.skin, mean,
                                             remember=remember)
        ring = cv2.dilate(own, _KERNEL_3X3)  # own plus its ring, 0/1
        skin &= ring.view(bool)
    out[sl] = cv2.bitwise_and(_clean_u8(skin.view(np.uint8), config.skin), fg_u8).view(bool)
    return out
