"""Is the person in view the one initialised before? Stature and colours (face skin, shirt, trousers) after a loss."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinect_io.frames import RGBDFrame
from woz_console.perception import anthropometry as anth
from woz_console.perception.segmentation_config import InitialisationConfig, SkinConfig
from woz_console.perception.skin import MODEL_LEN, skin_map, within_skin_model
from woz_console.perception.types import Foreground, Initialisation


@dataclass(frozen=True)
class PersonLook:
    """One frame's look of a person, measured with a known person's vertical and stature.

    top_m: the foreground's top along up_cam (same heights as Initialisation.head_top_height_m);
    face_rg / shirt_rg / trousers_rg: median normalised (r, g) of the skin near the top and of
    the clothes on the trunk and the thighs (None when too few pixels were seen).
    """

    top_m: float
    face_rg: tuple[float, float] | None
    shirt_rg: tuple[float, float] | None
    trousers_rg: tuple[float, float] | None


def _median_rg(rgb: np.ndarray, min_px: int) -> tuple[float, float] | None:
    if len(rgb) < min_px:
        return None
    s = np.maximum(rgb.astype(np.float32).sum(axis=1), 1.0)
    return float(np.median(rgb[:, 0] / s)), float(np.median(rgb[:, 1] / s))


def look_of(frame: RGBDFrame, foreground: Foreground, init: Initialisation, *,
            config: InitialisationConfig, skin: SkinConfig, step: int = 2) -> PersonLook | None:
    """The foreground's PersonLook in init's frame of heights (every step-th pixel); None if nobody.

    The clothes are sampled where the start pose's clothes models are (InitialisationConfig
    clothes_band_ratios / trousers_band_ratios beside the face's centre line), leaving out the
    pixels of the person's own skin (bare forearms across the trunk).
    """
    if not foreground.found or foreground.mask is None:
        return None
    sub = foreground.mask[::step, ::step] & (frame.depth_m[::step, ::step] > 0)
    vs, us = np.nonzero(sub)
    if vs.size < 50:
        return None
    vs, us = vs * step, us * step
    p = frame.intrinsics.backproject(us, vs, frame.depth_m[vs, us])
    h = p @ np.asarray(init.up_cam, float)
    k = min(len(h) - 1, max(1, config.head_top_rank // (step * step)))
    top = float(np.partition(h, len(h) - 1 - k)[len(h) - 1 - k])
    stature = init.stature_m
    if not np.isfinite(stature):
        return PersonLook(top, None, None, None)
    rgb = frame.rgb[vs, us]
    min_px = max(10, skin.face_model_min_px // (step * step))
    face = h >= top - anth.HEAD_TOP_TO_CHIN_RATIO * stature
    face_skin = face & skin_map(rgb[None], config=skin)[0]
    face_rg = _median_rg(rgb[face_skin], min_px)
    mid = float(np.median(p[face, 0])) if face.any() else float(np.median(p[:, 0]))
    own_skin = (within_skin_model(rgb[None], tuple(init.skin_rg[:MODEL_LEN]), config=skin)[0]
                if len(init.skin_rg) >= MODEL_LEN else np.zeros(len(h), bool))
    central = np.abs(p[:, 0] - mid) <= config.clothes_half_breadth_ratio * stature
    floor_h = init.head_top_height_m - stature
    garments = []
    for lo, hi in (config.clothes_band_ratios, config.trousers_band_ratios):
        band = central & (h >= floor_h + lo * stature) & (h <= floor_h + hi * stature)
        sel = band & ~own_skin
        if np.count_nonzero(sel) < min_px:
            # A garment whose chromaticity lies within the person's skin model (beige, brown,
            # dark grey: the model is of normalised r, g alone) is all "own skin": measured
            # whole, or the person could never be re-identified after a loss (tuning seeds 5
            # and 7: 2 of 12 start poses left neither garment; seed 5 hold 23, hands clasped
            # at 1.85 m, was then waited through for a start pose). Bare forearms across such
            # a garment shift its median little: their chromaticity is the garment's.
            sel = band
        garments.append(_median_rg(rgb[sel], min_px))
    return PersonLook(top, face_rg, garments[0], garments[1])


def _face_ok(init: Initialisation, face_rg: tuple[float, float], skin: SkinConfig) -> bool:
    """The face's median chromaticity within face_model_sigmas of the person's face model."""
    if len(init.skin_rg) < MODEL_LEN:
        return True  # no model to compare with (Chai & Ngan only)
    mu_r, mu_g, a, b, c = init.skin_rg[:MODEL_LEN]
    dr, dg = face_rg[0] - mu_r, face_rg[1] - mu_g
    return a * dr * dr + 2 * b * dr * dg + c * dg * dg <= skin.face_model_sigmas ** 2


def _rg_ok(a: tuple[float, float] | None, b: tuple[float, float] | None, tol: float) -> bool | None:
    if a is None or b is None:
        return None
    return math.hypot(a[0] - b[0], a[1] - b[1]) <= tol


def compare(init: Initialisation, known: PersonLook, look: PersonLook, *, config: InitialisationConfig,
            skin: SkinConfig) -> str:
    """"same" (stature, face skin and a garment agree, none differs), "other" (any clearly differs) or "unsure".

    known: the person's look in their start pose (measured when the initialisation was confirmed).
    The top may lie lower than the start pose's (leaning, bending: reid_top_below_m) but not
    higher beyond the crown's sway (new_person_top_m): a taller person is another person.
    """
    d_top = look.top_m - init.head_top_height_m
    body = [-config.reid_top_below_m <= d_top <= config.new_person_top_m,
            None if look.face_rg is None else _face_ok(init, look.face_rg, skin)]
    clothes = [_rg_ok(known.shirt_rg, look.shirt_rg, config.reid_clothes_rg),
               _rg_ok(known.trousers_rg, look.trousers_rg, config.reid_clothes_rg)]
    if False in body or False in clothes:
        return "other"
    # (a garment may be unseen -- covered by the arms, or a skin-coloured shirt left out as
    # skin -- but one of them must agree)
    if all(c is True for c in body) and True in clothes:
        return "same"
    return "unsure"


def reachable(dt_s: float, depth_m: float, lateral_m: float, last_depth_m: float | None,
              last_lateral_m: float | None, *, config: InitialisationConfig) -> bool:
    """Could the person have walked from where they were last seen to here in dt_s?"""
    if last_depth_m is None:
        return True
    dist = math.hypot(depth_m - last_depth_m, lateral_m - (last_lateral_m or 0.0))
    return dist <= config.new_person_lateral_m + config.reid_walk_speed_mps * max(0.0, dt_s)
