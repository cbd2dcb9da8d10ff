"""Paper II-D-2, step 6: upper/lower trunk between shoulders, waist and hips; lower body; upper arms (3D heights)."""

from __future__ import annotations

import cv2
import numpy as np

from kinect_io.body import PartLabel
from kinect_io.frames import RGBDFrame
from woz_console.perception.body_geometry import BodyGeometry, body_geometry
from woz_console.perception.mask_views import as_u8
from woz_console.perception.partial_sort import np_median, np_percentile
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig
from woz_console.perception.separation import HeadAndLowerArms
from woz_console.perception.trunk_front import _arm_corridors, _not_in_front
from woz_console.perception.trunk_occlusion import arm_strip, behind_occluding_edge, step_threshold_m
from woz_console.perception.types import Box, Initialisation


def _crop(mask: np.ndarray | None, box: Box) -> np.ndarray:
    """The box of a full-frame mask, as a contiguous copy (each later operation on a strided
    view of the frame costs ~2x one on the copy; the masks are each used several times)."""
    if mask is None:
        return np.zeros((box.height, box.width), bool)
    return np.ascontiguousarray(mask[box.y0:box.y1, box.x0:box.x1])


def _median(values: np.ndarray, at: np.ndarray | None = None) -> float | None:
    """Median of the finite values (of values[at]) on a 4000-sample subsample."""
    n = values.size if at is None else at.size
    # a 4000-sample median is exact enough (with at: only the subsample is gathered)
    v = values[:: max(1, n // 4000)] if at is None else values.take(at[:: max(1, n // 4000)])
    v = v[np.isfinite(v)]
    return float(np_median(v)) if v.size else None


def _legs(low: np.ndarray, cfg) -> np.ndarray:
    """The legs within the below-the-hips mask: opened, then its large connected components."""
    if not low.any():
        return low
    k = max(1, int(cfg.lower_body_open_px))
    # Only the mask's bounding box (plus the kernel's reach, so the opening sees the same
    # zeros around it) is worked on: the rows below the hips, not the whole person.
    x, y, w, h = cv2.boundingRect(low.view(np.uint8))
    y0, x0 = max(0, y - k), max(0, x - k)
    y1, x1 = min(low.shape[0], y + h + k), min(low.shape[1], x + w + k)
    sub = low[y0:y1, x0:x1]
    opened = cv2.morphologyEx(sub.view(np.uint8), cv2.MORPH_OPEN, np.ones((k, k), np.uint8)) if k > 1 else sub.view(np.uint8)
    # (labels without cv2's stats, areas by bincount: the same numbers; the stats pass costs
    # several times the labelling itself)
    n, comp = cv2.connectedComponents(opened, connectivity=8)
    out = np.zeros_like(low)
    if n <= 1:
        return out
    areas = np.bincount(comp.ravel(), minlength=n)
    areas[0] = 0
    keep = areas >= cfg.lower_body_min_fraction * areas.max()
    keep[0] = False
    out[y0:y1, x0:x1] = keep.take(comp) & sub  # (take: ~3x cheaper than keep[comp])
    return out


def _person_depth(sel: np.ndarray, depth_f: np.ndarray) -> float:
    """The person's median depth (m) over the crop's pixels ``sel`` (a 2000-sample median)."""
    at = np.flatnonzero(sel)  # (only the subsample's depths are gathered)
    return max(0.5, float(np_median(depth_f[at[:: max(1, at.size // 2000)]]))) if at.size else 2.0


def _open_thin(rest: np.ndarray, width_px: int) -> np.ndarray:
    """rest without its parts thinner than width_px (a morphological opening over its box)."""
    k = int(width_px)
    if k < 2:
        return rest
    x, y, w, h = cv2.boundingRect(rest.view(np.uint8))
    y0, x0 = max(0, y - k), max(0, x - k)
    y1, x1 = min(rest.shape[0], y + h + k), min(rest.shape[1], x + w + k)
    out = np.zeros_like(rest)
    sub = rest[y0:y1, x0:x1].view(np.uint8)
    kernel, a = np.ones((k, k), np.uint8), k // 2
    # (erosion, then dilation by the reflected square: cv2's MORPH_OPEN with an even size uses one
    # anchor for both and shifts the result by a pixel)
    eroded = cv2.erode(sub, kernel, anchor=(a, a))
    out[y0:y1, x0:x1] = cv2.dilate(eroded, kernel, anchor=(k - 1 - a, k - 1 - a)).view(bool) & rest[y0:y1, x0:x1]
    return out


def _neck_lateral(sel: np.ndarray, hts: np.ndarray, latc: np.ndarray, fraction: float) -> float | None:
    """Lateral position of the neck: median lateral of the head skin's lowest `fraction` of height.

    sel: the head skin's pixels with a height (head & finite)."""
    if np.count_nonzero(sel) < 20:
        return None
    h, lat = hts[sel], latc[sel]
    lo, hi = np_percentile(h, 2.0, weak=False), np_percentile(h, 98.0, weak=False)
    neck = h <= lo + fraction * (hi - lo)
    return float(np_median(lat[neck])) if np.count_nonzero(neck) >= 10 else None


def _trunk_midline(hts: np.ndarray, mid_low: float | None, h_low: float, neck_lat: float | None,
                   h_neck: float, fallback: float) -> np.ndarray | float:
    """The trunk's midline lateral position at each pixel's height: lower trunk centre -> neck."""
    if mid_low is None or neck_lat is None or h_neck - h_low < 0.05:
        return fallback
    s = (hts - h_low) / (h_neck - h_low)
    return np.where(np.isfinite(s), mid_low + s * (neck_lat - mid_low), fallback)



def _join_occluded_pieces(lut: np.ndarray, comp: np.ndarray, small: np.ndarray, left: np.ndarray,
                          forearms: np.ndarray, gap_px: float) -> None:
    """Give the small remaining pieces that continue an upper arm behind a forearm its label (in lut).

    A forearm lying across an upper arm (crossed arms, a hand at the other elbow or the chin)
    cuts the arm's visible surface in two; the piece beyond it, under the area a part must
    have, came and went with the cut frame to frame. A piece is the same arm when it lies on
    that arm's side of the midline, touches a lower arm, and lies within gap_px (a forearm's
    breadth at the person's depth: the width of what hides the arm between them; a square
    neighbourhood) of it.
    lut: component -> label (upper arms set), updated; comp: the components' crop labels;
    small: which components may join; left: components left of the midline (person's left).
    """
    if not small.any() or not forearms.any():
        return
    n = len(lut)
    k3 = np.ones((3, 3), np.uint8)
    touch = np.bincount(comp[cv2.dilate(as_u8(forearms), k3) > 0], minlength=n) > 0
    small = small & touch
    small[0] = False
    if not small.any():
        return
    k = max(3, 2 * int(round(gap_px)) + 1)
    kernel = np.ones((k, k), np.uint8)  # (square: separable, so cheap at any size)
    arm_lab = lut.take(comp)
    for part, side in ((PartLabel.LEFT_UPPER_ARM, left), (PartLabel.RIGHT_UPPER_ARM, ~left)):
        arm = arm_lab == int(part)
        if not arm.any():
            continue
        near = np.bincount(comp[cv2.dilate(as_u8(arm), kernel) > 0], minlength=n) > 0
        lut[small & side & near] = part



def _band_depth_m(upper: np.ndarray, depth_f: np.ndarray) -> float:
    """The chest band's depth: the median of at most ~500 of its candidates' readings (2 m
    without any), for the image sizes of _behind_edge's and _arm_strip's metric widths."""
    zs = depth_f.take(upper[:: max(1, upper.size // 500)])
    return float(np_median(zs)) if zs.size else 2.0


def _behind_edge(upper: np.ndarray, midline, lat_f: np.ndarray, depth_f: np.ndarray, w: int,
                 stature: float, fx: float, cfg, foreground) -> np.ndarray:
    """(len(upper),) bool: the upper trunk's candidates beyond an arm's occluding edge
    (trunk_occlusion.behind_occluding_edge, TrunkConfig.occluding_step_*)."""
    zt = _band_depth_m(upper, depth_f)
    thr = step_threshold_m(zt, cfg.occluding_step_min_m, cfg.occluding_step_levels, foreground)
    open_px = int(round(cfg.front_seed_ratio * stature * fx / max(zt, 0.3)))
    return behind_occluding_edge(upper, w, depth_f, lat_f.take(upper) > midline, thr,
                                 cfg.occluding_step_gap_px, open_px)


def _arm_strip(upper: np.ndarray, outside: np.ndarray, depth_f: np.ndarray, w: int, stature: float,
               fx: float, cfg, holes: np.ndarray) -> np.ndarray:
    """(len(upper),) bool: the chest band's candidates that are an adjoining upper arm's inner
    strip (trunk_occlusion.arm_strip, TrunkConfig.arm_strip_*); holes: (h, w) the crop's
    foreground pixels without a reading."""
    b_px = cfg.arm_strip_breadth_ratio * stature * fx / max(_band_depth_m(upper, depth_f), 0.3)
    return arm_strip(upper, outside, w, depth_f, b_px,
                     max(cfg.arm_strip_min_out_px, int(np.ceil(cfg.arm_strip_min_out_share * b_px))),
                     cfg.arm_strip_behind_m, holes, int(np.ceil(cfg.arm_strip_min_take_share * b_px)))


def segment_trunks(frame: RGBDFrame, foreground_mask: np.ndarray, parts: HeadAndLowerArms,
                   initialisation: Initialisation, *,
                   config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG,
                   geometry: BodyGeometry | None = None,
                   person_depth_m: float | None = None) -> tuple[np.ndarray, tuple[str, ...]]:
    """Label every foreground pixel with a PartLabel (paper II-D-2).

    Head = the head skin region plus the person's data above the shoulders next to it (hair);
    shoulders = the minimum height of the head region. Upper trunk = shoulders -> waist,
    lower trunk = waist -> hips (heights from initialisation, along up_cam), each within
    the trunk's lateral half-width of its midline. What remains: lower body = the largest
    remaining region with the lowest centroid (with everything else below the hips), and
    the remaining regions either side of the midline are the upper arms.

    geometry: body_geometry of the foreground mask's bounding box (computed here when None).
    person_depth_m: the person's median depth (Foreground.person_depth_m: the median over the
    same foreground pixels with a reading); measured here on a subsample when None.
    Returns (labels (H, W) uint8, notes).
    """
    cfg = config.trunks
    H, W = foreground_mask.shape
    labels = np.zeros((H, W), np.uint8)
    notes: list[str] = []
    if geometry is not None:  # (of the mask's bounding box: its crop is the box)
        h, w = geometry.heights_m.shape
        x, y = geometry.x0, geometry.y0
    else:
        x, y, w, h = cv2.boundingRect(as_u8(foreground_mask))
    if w == 0 or h == 0:
        return labels, ("no foreground",)
    box = Box(x, y, x + w, y + h)
    geo = geometry or body_geometry(frame, box, initialisation.up_cam)
    fg = _crop(foreground_mask, box)
    # The crop's labels, contiguous (flat indices address them), pasted into the frame at the end.
    lab = np.zeros((h, w), np.uint8)
    lab_f = lab.ravel()
    hts, latc = geo.heights_m, geo.lateral_m
    hts_f, lat_f = hts.ravel(), latc.ravel()
    depth_f = (geo.depth_m if geo.depth_m is not None
               else np.ascontiguousarray(frame.depth_m[box.y0:box.y1, box.x0:box.x1])).ravel()
    head = _crop(parts.head, box)
    la_l, la_r = _crop(parts.left_lower_arm, box), _crop(parts.right_lower_arm, box)
    skin = head | la_l | la_r
    stature = initialisation.stature_m
    shoulder = None
    if head.any():
        hh = hts[head]
        hh = hh[np.isfinite(hh)][:: max(1, hh.size // 3000)]
        if hh.size:
            shoulder = float(np_percentile(hh, 2.0))
    if shoulder is None:
        shoulder = initialisation.shoulder_height_m
        notes.append("shoulders from initialisation (no head region)")
    waist, hip = initialisation.waist_height_m, initialisation.hip_height_m
    if shoulder <= waist:
        shoulder = initialisation.shoulder_height_m
        notes.append("head region below the waist: shoulders from initialisation")
    body = fg & ~skin
    finite = np.isfinite(hts)
    body_f = body & finite
    band_u = body_f & (hts > waist) & (hts <= shoulder)
    band_l = body_f & (hts > hip) & (hts <= waist)
    idx_u, idx_l = np.flatnonzero(band_u), np.flatnonzero(band_l)
    mid_u = _median(lat_f, idx_u)
    mid_l = _median(lat_f, idx_l)
    if mid_u is None:
        mid_u = mid_l
    if mid_l is None:
        mid_l = mid_u
    head_f = head & finite
    neck_lat = _neck_lateral(head_f, hts, latc, cfg.neck_fraction)
    # Head: its skin plus data above the shoulders within the head's lateral extent (hair).
    if head.any():
        hl = latc[head_f]
        hl = hl[:: max(1, hl.size // 3000)]
        if hl.size:
            lo, hi = np_percentile(hl, 2, weak=False), np_percentile(hl, 98, weak=False)
            above = body_f & (hts > shoulder) & (latc >= lo - 0.04) & (latc <= hi + 0.04)
            head = head | above
            body &= ~above
    lab[head] = PartLabel.HEAD
    lab[la_l] = PartLabel.LEFT_LOWER_ARM
    lab[la_r] = PartLabel.RIGHT_LOWER_ARM
    if mid_u is not None:
        # (the bands hold no head pixel: skin is out of body, the hair is above the shoulders)
        midline = _trunk_midline(hts_f[idx_u], mid_l, 0.5 * (waist + hip), neck_lat, shoulder, mid_u)
        half_u = initialisation.chest_half_breadth_m or cfg.upper_trunk_half_width_ratio * stature
        in_u = np.abs(lat_f[idx_u] - midline) <= half_u
        upper = idx_u[in_u]
        keep = None
        if cfg.arm_strip_breadth_ratio > 0 and upper.size:
            keep = ~_arm_strip(upper, idx_u[~in_u], depth_f, w, stature, frame.intrinsics.fx, cfg, fg & ~finite)
            upper = upper[keep]
        if cfg.occluding_step_min_m > 0 and upper.size:
            mid_up = midline[in_u] if isinstance(midline, np.ndarray) else midline  # (at upper's pixels)
            if keep is not None and isinstance(mid_up, np.ndarray):
                mid_up = mid_up[keep]
            upper = upper[~_behind_edge(upper, mid_up, lat_f, depth_f, w, stature, frame.intrinsics.fx, cfg,
                                        config.foreground)]
        grow_shape, seed_px = None, 1
        corridors = None
        if cfg.arm_corridor_half_width_ratio > 0:
            c_mid = neck_lat if neck_lat is not None else mid_u
            corridors = lambda: _arm_corridors(la_l, la_r, hts, latc, c_mid, shoulder, stature, cfg)  # noqa: E731
        if cfg.front_grow_m > 0 or corridors is not None:
            # the narrowest limb's half breadth at the trunk's depth: the growth's seed patch
            zt = depth_f[upper[:: max(1, upper.size // 500)]] if upper.size else depth_f[:0]
            zt = float(np_median(zt[zt > 0])) if np.any(zt > 0) else 2.0
            grow_shape = (h, w)
            seed_px = int(round(cfg.front_seed_ratio * stature * frame.intrinsics.fx / max(zt, 0.3)))
        lab_f[_not_in_front(upper, hts_f, lat_f, depth_f, cfg, grow_shape, seed_px, corridors)] = PartLabel.UPPER_TRUNK
        lower = idx_l[np.abs(lat_f[idx_l] - mid_l) <= cfg.lower_trunk_half_width_ratio * stature]
        if cfg.front_grow_m <= 0:
            grow_shape = None  # (the corridors are the upper trunk's: the lower trunk as before)
        lab_f[_not_in_front(lower, hts_f, lat_f, depth_f, cfg, grow_shape, seed_px)] = PartLabel.LOWER_TRUNK
    else:
        notes.append("no trunk data between the shoulders and the hips")
    # Everything remaining below the hips is the lower body (legs); above the hips only the
    # upper arms remain. (Splitting at the hip height first keeps a hanging upper arm that
    # touches the thigh's side from joining the legs' region.)
    unlabelled = fg & (lab == 0)
    low = unlabelled & finite & (hts < hip)
    legs = _legs(low, cfg)
    lab[legs] = PartLabel.LOWER_BODY
    dropped = low & ~legs  # below the hips but not legs: left unlabelled (not an upper arm either)
    rest = unlabelled & ~low  # (= fg & (lab == 0) & ~dropped: the legs are labelled now)
    # (the strips thinner than arm_open_px are labelled by the gap filling below, not as the part
    # they join; the parts, their areas and sides are decided on the whole of rest)
    thin = rest & ~_open_thin(rest, cfg.arm_open_px) if cfg.arm_open_px > 1 and rest.any() else None
    n_lab, comp = cv2.connectedComponents(rest.view(np.uint8), connectivity=8)
    if n_lab > 1:
        z = max(0.5, person_depth_m) if person_depth_m else _person_depth(fg & finite, depth_f)
        min_px = cfg.min_part_area_m2 * frame.intrinsics.fx * frame.intrinsics.fy / (z * z)
        # (rest's pixels in image order, so each component's sums run in the same order as
        # over the whole crop; the crop-sized temporaries are gone)
        ri = np.flatnonzero(rest)
        lab_r = comp.ravel().take(ri)
        fin_r = finite.ravel().take(ri)
        ok_at = ri[fin_r]
        lab_ok = lab_r[fin_r]
        n_ok = np.bincount(lab_ok, minlength=n_lab)
        cnt = n_ok.astype(float)
        sh = np.bincount(lab_ok, weights=hts_f.take(ok_at), minlength=n_lab)
        sl = np.bincount(lab_ok, weights=lat_f.take(ok_at), minlength=n_lab)
        # each component's area: its pixels with a height (counted above) plus those without
        # (few: no reading) -- cv2's stats area, without its pass over the crop
        areas = n_ok + np.bincount(lab_r[~fin_r], minlength=n_lab)
        has = cnt > 0
        comp_h = np.where(has, sh / np.maximum(cnt, 1), np.nan)
        comp_l = np.where(has, sl / np.maximum(cnt, 1), np.nan)
        cand_mask = (areas >= min_px) & has
        cand_mask[0] = False
        lut = np.zeros(n_lab, np.uint8)
        if not low.any() and cand_mask.any():
            # No data below the hips (legs hidden): the paper's rule, the largest remaining
            # region that has the lowest centroid -- unless it is above the waist (then the
            # legs are out of view and what remains is upper arms).
            big = areas[cand_mask].max()
            pool = np.nonzero(cand_mask & (areas >= 0.5 * big))[0]
            k = int(pool[np.argmin(comp_h[pool])])
            if comp_h[k] <= waist:
                lut[k] = PartLabel.LOWER_BODY
                cand_mask[k] = False
        if mid_u is not None:
            # The upper arms: the remaining region(s) on each side of the upper trunk's midline.
            lut[cand_mask & (comp_l > mid_u)] = PartLabel.LEFT_UPPER_ARM
            lut[cand_mask & (comp_l <= mid_u)] = PartLabel.RIGHT_UPPER_ARM
            if cfg.occluded_join_ratio > 0 and cand_mask.any():
                gap_px = cfg.occluded_join_ratio * stature * frame.intrinsics.fx / z
                # (a piece of arm beyond a forearm is at least a forearm's breadth square:
                # specks and rims next to a hand are not)
                joinable = has & (lut == 0) & (areas >= gap_px * gap_px * frame.intrinsics.fy / frame.intrinsics.fx)
                _join_occluded_pieces(lut, comp, joinable, comp_l > mid_u, la_l | la_r, gap_px)
        if lut.any():
            arm = lut.take(lab_r)  # (take: ~3x cheaper than lut[...])
            sel = arm > 0
            if thin is not None:
                sel &= ~thin.ravel().take(ri)
            lab_f[ri[sel]] = arm[sel]
    # Foreground pixels left unlabelled (no depth reading, or slivers between parts) take the
    # label of the nearest labelled pixel, within a few pixels.
    gaps = fg & (lab == 0) & ~dropped
    if gaps.any() and lab.any():
        k = int(2 * cfg.fill_gap_px + 1)
        grown = cv2.dilate(lab, np.ones((k, k), np.uint8))  # the largest label id nearby: fine for slivers
        lab[gaps] = grown[gaps]
    labels[box.y0:box.y1, box.x0:box.x1] = lab
    return labels, tuple(notes)
