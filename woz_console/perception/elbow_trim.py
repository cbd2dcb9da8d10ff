"""The elbow end of a lower-arm skin region, and bare upper-arm skin trimmed off it at the elbow's neck (ours; paper II-D-1 is silent)."""

from __future__ import annotations

import math

import cv2
import numpy as np

from woz_console.perception.delaunay_split import RectCache, _outline, _rect, _split_outline, two_largest_sum
from woz_console.perception.forearm_strips import _nonzero
from woz_console.perception.mask_views import as_u8
from woz_console.perception.segmentation_config import SeparationConfig


def _ends(mask: np.ndarray, offset_px: tuple[int, int] = (0, 0),
          rects: RectCache | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The two ends (image x, y) of a region along its major axis (mean of the extreme 5 %);
    offset_px: where mask's (0, 0) lies in the frame (a crop)."""
    x, y, w, h = _rect(mask, rects)
    sub = mask[y:y + h, x:x + w]
    x, y = x + offset_px[0], y + offset_px[1]
    mo = cv2.moments(as_u8(sub), binaryImage=True)
    if mo["m00"] == 0:
        c = np.array([x, y], float)
        return c, c
    cx, cy = mo["m10"] / mo["m00"], mo["m01"] / mo["m00"]
    theta = 0.5 * math.atan2(2 * mo["mu11"], mo["mu20"] - mo["mu02"])
    ys, xs = np.nonzero(sub)
    t = (xs - cx) * math.cos(theta) + (ys - cy) * math.sin(theta)
    k = max(1, len(t) // 20)
    lo = np.argpartition(t, k - 1)[:k]
    hi = np.argpartition(-t, k - 1)[:k]
    # (means of integer coordinates by exact integer sums: the same float64 values as .mean())
    e0 = np.array([int(xs[lo].sum()) / k + x, int(ys[lo].sum()) / k + y])
    e1 = np.array([int(xs[hi].sum()) / k + x, int(ys[hi].sum()) / k + y])
    return e0, e1


def elbow_end(mask: np.ndarray, midline_x_px: float, px_per_m: float, *,
              lateral_tie_m: float = 0.08, offset_px: tuple[int, int] = (0, 0),
              rects: RectCache | None = None,
              ends: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The end of a lower arm nearer the elbow (image x, y).

    The elbow is the more lateral end (farther from the body midline): the hand reaches in
    towards the head, chin, other arm or lap. When both ends are about equally lateral (arm
    hanging) the elbow is the upper end. (Crossed arms: see separate_regions.) ends: _ends(mask,
    offset_px) when the caller has them.
    """
    e0, e1 = _ends(mask, offset_px, rects) if ends is None else ends
    lat0, lat1 = abs(e0[0] - midline_x_px), abs(e1[0] - midline_x_px)
    if abs(lat0 - lat1) > lateral_tie_m * px_per_m:
        return e0 if lat0 > lat1 else e1
    return e0 if e0[1] < e1[1] else e1


def trim_upper_arm_skin(mask: np.ndarray, midline_x_px: float, px_per_m: float,
                        cfg: SeparationConfig, *, elbow_px: np.ndarray | None = None,
                        rects: RectCache | None = None) -> np.ndarray:
    """A lower-arm region without the upper-arm skin above the elbow (short sleeves, ours).

    Below a short sleeve the upper arm's skin joins the forearm's into one skin region, which
    Table I calls a lower arm; the elbow between them is a neck of the region (the bent joint's
    notch). Cut at that neck (split_delaunay, Case 3b's method) when the piece cut off lies at
    the elbow end and is no longer than the bare upper arm below a sleeve can be; the pixels
    left over go to the upper arm in step 6 (the remaining 3D data). elbow_px: elbow_end(mask,
    midline_x_px, px_per_m) when the caller has it.
    """
    # Worked on the region's bounding box (every step below is translation invariant).
    x, y, w, h = _rect(mask, rects)
    if w == 0:
        return mask
    sub = mask[y:y + h, x:x + w]
    kept = _trim_crop(sub, (x, y), midline_x_px, px_per_m, cfg, elbow_px)
    if kept is sub:
        return mask
    out = np.zeros_like(mask)
    out[y:y + h, x:x + w] = kept
    return out


def _trim_crop(mask: np.ndarray, offset_px: tuple[int, int], midline_x_px: float, px_per_m: float,
               cfg: SeparationConfig, elbow_px: np.ndarray | None = None) -> np.ndarray:
    """trim_upper_arm_skin on a crop at offset_px (mask itself when nothing is cut off); positions
    are compared in frame coordinates (integer offsets added first: the same numbers as uncropped)."""
    ox, oy = offset_px
    outline = _outline(mask, cfg)
    # The cheap test first: no chord's ends can turn inwards enough for a neck (a straight or
    # convex forearm outline) -- split_delaunay would fail, so skip its triangulation.
    min_neck = max(cfg.min_neck_concavity, cfg.upper_arm_min_neck_concavity)
    if not outline or outline.max_neck_concavity() < min_neck:
        return mask
    # (on the crop at its offset: the same numbers as on the frame, so the caller's may be used)
    elbow = elbow_end(mask, midline_x_px, px_per_m, offset_px=offset_px) if elbow_px is None else elbow_px
    # Then the same at the elbow end: a cut is only kept when the piece cut off is the short
    # upper-arm skin there, so both ends of its chord lie within upper_arm_neck_reach_m of the
    # elbow end (+ the 2 px the cut runs past them); when no two outline points there turn
    # inwards enough for a neck, no cut would be kept.
    reach_px = cfg.upper_arm_neck_reach_m * px_per_m + 3.0
    near = np.hypot(outline.pts[:, 0] + (outline.ox + ox) - elbow[0],
                    outline.pts[:, 1] + (outline.oy + oy) - elbow[1]) <= reach_px
    if two_largest_sum(outline.concavity[near]) < min_neck:
        return mask
    # The neck searched for is the elbow's: chords with both ends near the elbow end only (the
    # region's best neck anywhere was the wrist or the hands' meeting on some frames of a still
    # pose and the elbow on others, so the trim came and went).
    res = _split_outline(mask, outline, cfg, min_side_fraction=cfg.upper_arm_min_side_fraction,
                         chord_ends=near if cfg.upper_arm_neck_at_elbow else None, min_neck_concavity=min_neck)
    if not res:
        return mask
    a, b = res
    na, nb = int(a.sum()), int(b.sum())
    small, big = (a, b) if na < nb else (b, a)
    if min(na, nb) > cfg.upper_arm_max_fraction * (na + nb):
        return mask
    ys, xs = _nonzero(small)
    ys, xs = ys + oy, xs + ox
    d_small = float(np.min(np.hypot(xs - elbow[0], ys - elbow[1])))
    ys2, xs2 = _nonzero(big)
    ys2, xs2 = ys2 + oy, xs2 + ox
    d_big = float(np.min(np.hypot(xs2 - elbow[0], ys2 - elbow[1])))
    if d_small >= d_big or ys.mean() >= ys2.mean():
        # the neck is the wrist (or elsewhere), not the elbow; or the piece hangs below the
        # rest, which the upper arm (elbow -> shoulder) does not: a forearm bent down from a
        # hand on the head, kept whole as the paper keeps it
        return mask
    e0, e1 = _ends(small, offset_px)
    if float(np.hypot(*(e1 - e0))) > cfg.upper_arm_skin_max_m * px_per_m:
        return mask
    return big
