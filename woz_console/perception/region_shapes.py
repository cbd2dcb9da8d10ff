"""Shape tests on skin regions and their pieces for separation (paper II-D-1): how head-like, larger than a head, two forearm strips."""

from __future__ import annotations

import math

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.delaunay_split import RectCache, _rect
from woz_console.perception.forearm_strips import _nonzero, _strip_fit
from woz_console.perception.partial_sort import np_percentile
from woz_console.perception.segmentation_config import SegmentationConfig, SeparationConfig
from woz_console.perception.skin_regions import region_shape_moments


def _three_parts(pieces: list[np.ndarray], region, intrinsics: CameraIntrinsics, config: SegmentationConfig,
                 headness, rects: RectCache) -> str | None:
    """Whether a region's two pieces hold three parts (the case_4_from_3b test): "head" when
    its head-like piece is larger than any head, else "arm" when its other piece is larger than
    any lower arm (Case 2's own area bound) or is two forearm strips (_two_strips), else None."""
    if len(pieces) != 2 or not config.separation.case_4_from_3b:
        return None
    ppm_r = intrinsics.fx / max(region.depth_m, 0.3)
    head_p, arm_p = sorted(pieces, key=headness)
    if _too_big_for_a_head(head_p, ppm_r, config.separation, rects):
        return "head"
    if int(arm_p.sum()) > config.table_i.lower_arm_area_max_m2 * ppm_r * ppm_r:
        return "arm"
    if config.separation.case_4_second_strip_min_m > 0 and _two_strips(arm_p, ppm_r, config.separation, rects):
        return "arm"
    return None


def _two_strips(mask: np.ndarray, px_per_m: float, cfg: SeparationConfig, rects: RectCache) -> bool:
    """The piece is two forearms, not one: what the straight strip of a forearm's breadth
    holding most of it leaves (at least crossed_min_rest_fraction of it, as split_crossed
    asks) holds a second straight strip longer than any hand or upper-arm skin piece
    (SeparationConfig.case_4_second_strip_min_m)."""
    ys, xs = _nonzero(mask, rects)
    if xs.size < 40:
        return False
    hw = max(1.5, cfg.crossed_strip_half_width_m * px_per_m)
    fx, fy = (xs - xs.mean()).astype(np.float64), (ys - ys.mean()).astype(np.float64)
    angles = np.deg2rad(np.arange(0.0, 180.0, cfg.crossed_angle_step_deg))
    _, _, inl = _strip_fit(fx, fy, hw, angles)
    rest = ~inl
    if np.count_nonzero(rest) < max(20, cfg.crossed_min_rest_fraction * xs.size):
        return False
    c, u, inl2 = _strip_fit(fx[rest], fy[rest], hw, angles)
    t = (fx[rest][inl2] - c[0]) * u[0] + (fy[rest][inl2] - c[1]) * u[1]
    if t.size < 20:
        return False
    # (its extent between the 1st and 99th percentiles along its axis, as split_crossed's segments)
    return float(np_percentile(t, 99) - np_percentile(t, 1)) >= cfg.case_4_second_strip_min_m * px_per_m


# _headness at or below which a piece counts as near the head position: its shape terms stay
# under 1 (eccentricity < 1 less a log-size bonus), so a piece scoring over 2 lies over ~0.25 m
# from where the head should be (separation: away_from_head, a traced face, a Case 1 head).
NEAR_HEAD_HEADNESS = 2.0


def _headness(mask: np.ndarray, expected_head_px: tuple[float, float] | None, px_per_m: float,
              rects: RectCache | None = None) -> float:
    """Lower is more head-like: round (low eccentricity), large, and near where the head should be.

    expected_head_px: image (x, y) of the head's centre predicted from the person's top and
    body midline; a piece 0.25 m away from it scores +1 (more than any shape difference).
    """
    x, y, w, h = _rect(mask, rects)
    sub = mask[y:y + h, x:x + w]
    n, _, ecc, mo = region_shape_moments(sub)
    score = ecc - 0.05 * math.log(max(n, 1))
    if expected_head_px is not None and n:
        # (the centroid from the moments: the pixels' mean position, the same float64 values)
        d = math.hypot(mo["m10"] / mo["m00"] + x - expected_head_px[0],
                       mo["m01"] / mo["m00"] + y - expected_head_px[1])
        score += d / (0.25 * px_per_m)
    return score


def _contains(mask: np.ndarray, point_px: tuple[float, float], px_per_m: float, radius_m: float = 0.06) -> bool:
    """Some of the region lies within radius_m of the point."""
    r = int(max(1, radius_m * px_per_m))
    x, y = int(round(point_px[0])), int(round(point_px[1]))
    sub = mask[max(0, y - r):y + r + 1, max(0, x - r):x + r + 1]
    return bool(sub.any())


def _too_big_for_a_head(mask: np.ndarray, px_per_m: float, cfg: SeparationConfig,
                        rects: RectCache | None = None) -> bool:
    """The region's minimum-area rectangle is broader or longer than any head skin region."""
    x, y, w, h = _rect(mask, rects)
    sub = mask[y:y + h, x:x + w].astype(np.uint8)
    if cv2.countNonZero(sub) < 5:
        return False
    # The rectangle of the outer outlines' points: minAreaRect works on the points' convex hull,
    # which the outlines span (the same rectangle as of all pixels, tested; ~3x less work).
    contours, _ = cv2.findContours(sub, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    short, long_ = sorted(cv2.minAreaRect(np.concatenate(contours))[1])
    return short > cfg.head_max_breadth_m * px_per_m or long_ > cfg.head_max_length_m * px_per_m


def _reaches_head(mask: np.ndarray, expected_head_px: tuple[float, float] | None,
                  rects: RectCache | None = None) -> bool:
    if expected_head_px is None:
        return False
    x, y, w, h = _rect(mask, rects)
    return y <= expected_head_px[1] and x <= expected_head_px[0] <= x + w


def _lies_across(mask: np.ndarray, midline_x_px: float, reach_px: float, rects: RectCache | None = None) -> bool:
    """Wider than tall and reaching reach_px past the midline on both sides (crossed forearms)."""
    ys, xs = _nonzero(mask, rects)
    if xs.size == 0:
        return False
    width, height = xs.max() - xs.min() + 1, ys.max() - ys.min() + 1
    return bool(width > height and xs.min() <= midline_x_px - reach_px and xs.max() >= midline_x_px + reach_px)
