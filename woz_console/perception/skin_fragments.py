"""Between steps 3 and 4 (ours): re-join a lower arm's pieces split at the wrist, so Table I sees one region.

See FragmentConfig (segmentation_config.py) for why. Pure: a skin mask and the depth image in,
a new skin mask out (the original pixels plus thin bridges across the gaps it closed).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.partial_sort import np_median
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig
from woz_console.perception.skin_regions import SkinComponents, moment_ellipse, skin_components

__all__ = ["rejoin_fragments"]


def _axis(comp_mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float] | None:
    """(centroid (x, y), unit major axis, half length along it, eccentricity) of a crop mask."""
    mo = cv2.moments(comp_mask.astype(np.uint8), binaryImage=True)
    if mo["m00"] <= 0:
        return None
    l1, _, ecc, theta = moment_ellipse(mo)
    c = np.array([mo["m10"] / mo["m00"], mo["m01"] / mo["m00"]])
    # A uniform bar of length L has variance L^2 / 12 along it: half length = sqrt(3 l1).
    return c, np.array([math.cos(theta), math.sin(theta)]), math.sqrt(3.0 * l1), ecc


def _end_depth_m(dcrop: np.ndarray, box: tuple[int, int], sub: np.ndarray, centre: np.ndarray,
                 toward: np.ndarray, half: float, fallback_m: float) -> float:
    """Median reading of a region's end (its pixels in the last quarter of its length towards
    the unit direction toward; sub is its mask at crop offset box = (x, y)): a forearm slanting
    towards the camera meets the hand at its end's depth, not at its median's."""
    ys, xs = np.nonzero(sub)
    t = (xs + box[0] - centre[0]) * toward[0] + (ys + box[1] - centre[1]) * toward[1]
    end = t >= 0.5 * half
    d = dcrop[ys[end] + box[1], xs[end] + box[0]]
    d = d[d > 0]
    return float(np_median(d)) if d.size else fallback_m


def _gap_mostly_unread(dcrop: np.ndarray, p0: tuple[int, int], p1: tuple[int, int], gap_px: float) -> bool:
    """Between crop pixels p0 and p1 (x, y; their ends excluded) at most gap_px pixels have a
    depth reading: the rest of the gap is readings the sensor lost (FragmentConfig.missing_gap_m)."""
    n = max(abs(p1[0] - p0[0]), abs(p1[1] - p0[1]))
    if n < 2:
        return True
    t = np.arange(1, n) / n
    xs = np.rint(p0[0] + t * (p1[0] - p0[0])).astype(np.intp)
    ys = np.rint(p0[1] + t * (p1[1] - p0[1])).astype(np.intp)
    return int(np.count_nonzero(dcrop[ys, xs] > 0)) <= gap_px


def rejoin_fragments(skin_mask: np.ndarray, depth_m: np.ndarray, intrinsics: CameraIntrinsics, *,
                     config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG,
                     fallback_depth_m: float = 2.0,
                     components: SkinComponents | None = None) -> tuple[np.ndarray, int]:
    """Bridge each small skin piece to the elongated region whose end it continues.

    Args:
        skin_mask: (H, W) bool skin map (detect_skin).
        depth_m: (H, W) float32 metres, 0 = no reading.
        components: skin_components(skin_mask), when the caller has them (and passes the same
            to classify_skin_regions when nothing was joined: the mask is then unchanged).
    Returns:
        (new mask, number of pieces joined). The mask is a copy when anything was joined.
    """
    cfg = config.fragments
    if not cfg.enabled:
        return skin_mask, 0
    comps_ = skin_components(skin_mask) if components is None else components
    x, y, w, h = comps_.box
    if w == 0:
        return skin_mask, 0
    dcrop = depth_m[y:y + h, x:x + w]
    n_lab, lab, stats = comps_.n_labels, comps_.labels, comps_.stats
    if n_lab < 3:
        return skin_mask, 0
    f2 = intrinsics.fx * intrinsics.fy
    f = math.sqrt(f2)
    pieces = []
    for k in range(1, n_lab):
        bx, by, bw, bh, area = (int(v) for v in stats[k])
        sub = lab[by:by + bh, bx:bx + bw] == k
        d = dcrop[by:by + bh, bx:bx + bw][sub]
        pieces.append((k, (bx, by, bw, bh), area, d[d > 0], sub))
    head_min_px_m2 = config.table_i.head_area_min_m2 * f2
    # A piece is small below the least head area at its depth, its median reading, which is no
    # nearer than its nearest reading: pieces that large at their nearest reading are not small
    # (nor those under 4 px), and when none can be, the medians are not needed.
    if not any(4 <= area < head_min_px_m2 / max(float(d.min()) if d.size else float(fallback_depth_m), 0.3) ** 2
               for _, _, area, d, _ in pieces):
        return skin_mask, 0
    comps = []
    for k, box, area, d, sub in pieces:
        z = float(np_median(d)) if d.size else float(fallback_depth_m)
        comps.append((k, box, area, max(z, 0.3), sub))
    small = [c for c in comps if 4 <= c[2] < head_min_px_m2 / c[3] ** 2]
    if not small:
        return skin_mask, 0
    anchors = []
    for k, (bx, by, bw, bh), area, z, sub in comps:
        if area < config.table_i.noise_area_m2 * f2 / z ** 2:
            continue
        ax = _axis(sub)
        if ax is None or ax[3] < cfg.min_eccentricity:
            continue
        c, u, half, _ = ax
        anchors.append((k, c + (bx, by), u, half, z, (bx, by), sub))
    if not anchors:
        return skin_mask, 0
    out_crop = skin_mask[y:y + h, x:x + w].astype(np.uint8)
    joined = 0
    cos_max = math.cos(math.radians(cfg.max_axis_angle_deg))
    for k, (bx, by, bw, bh), area, z, sub in small:
        gap_px = cfg.gap_m * f / z
        missing_px = cfg.missing_gap_m * f / z
        ys, xs = np.nonzero(sub)
        centre = np.array([xs.mean() + bx, ys.mean() + by])
        own = _axis(sub) if cfg.piece_axis_aligned else None
        for ka, ca, u, half, za, abox, asub in anchors:
            if ka == k:
                continue
            v = centre - ca
            dist = float(np.linalg.norm(v))
            if dist < 1e-6 or abs(float(v @ u)) / dist < cos_max or abs(float(v @ u)) < 0.7 * half:
                continue  # not beyond the anchor's end along its axis
            if own is not None and own[3] >= cfg.min_eccentricity and abs(float(own[1] @ u)) < cos_max:
                continue  # an elongated piece across the axis: not a hand continuing it
            z_end = (_end_depth_m(dcrop, abox, asub, ca, u if float(v @ u) > 0 else -u, half, za)
                     if cfg.at_end_depth else za)
            if abs(z_end - z) > cfg.max_depth_step_m:
                continue  # not at the depth of the end it would continue
            # The nearest pair of pixels, searched in a window around the piece.
            r = int(math.ceil(gap_px + missing_px)) + 1
            wx0, wy0 = max(0, bx - r), max(0, by - r)
            wx1, wy1 = min(w, bx + bw + r), min(h, by + bh + r)
            win = lab[wy0:wy1, wx0:wx1]
            not_anchor = (win != ka).astype(np.uint8)
            if not_anchor.all():
                continue
            dist_to_anchor = cv2.distanceTransform(not_anchor, cv2.DIST_L2, 5)
            piece = win == k
            dp = np.where(piece, dist_to_anchor, np.inf)
            iy, ix = np.unravel_index(int(np.argmin(dp)), dp.shape)
            if float(dp[iy, ix]) > gap_px + missing_px + 1.0:
                continue
            # the anchor pixel nearest to that piece pixel
            rr = int(math.ceil(dp[iy, ix])) + 1
            sy0, sx0 = max(0, iy - rr), max(0, ix - rr)
            ay, axx = np.nonzero(win[sy0:iy + rr + 1, sx0:ix + rr + 1] == ka)
            if ay.size == 0:
                continue
            jj = int(np.argmin((ay + sy0 - iy) ** 2 + (axx + sx0 - ix) ** 2))
            p0 = (int(ix + wx0), int(iy + wy0))
            p1 = (int(axx[jj] + sx0 + wx0), int(ay[jj] + sy0 + wy0))
            if float(dp[iy, ix]) > gap_px + 1.0 and not _gap_mostly_unread(dcrop, p0, p1, gap_px):
                continue  # longer than a strap's gap and not for want of readings
            cv2.line(out_crop, p0, p1, 1, thickness=3)
            joined += 1
            break
    if not joined:
        return skin_mask, 0
    out = skin_mask.copy()
    # The original skin plus the bridges (3 px lines no longer than gap_m).
    out[y:y + h, x:x + w] |= out_crop > 0
    return out, joined
