"""Paper II-D-1, step 5: separate touching skin regions (3a major axis, 3b/4 Delaunay necks) into head and lower arms."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.delaunay_split import RectCache, _rect, split_delaunay
from woz_console.perception.elbow_trim import _ends, _nonzero, elbow_end, trim_upper_arm_skin
from woz_console.perception.forearm_strips import (_line_distance, _pixels_mask, _strip_fit, split_by_depth,
                                                   split_crossed)
from woz_console.perception.kinect_noise import kinect_edge_threshold_m
from woz_console.perception.head_rows import trace_face
from woz_console.perception.mask_views import as_u8
from woz_console.perception.partial_sort import np_percentile
from woz_console.perception.segmentation_config import (DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig,
                                                        SeparationConfig)
from woz_console.perception.skin_regions import region_shape_moments
from woz_console.perception.types import SkinRegions


@dataclass(frozen=True, eq=False)
class HeadAndLowerArms:
    """The head and the person's left/right lower arm masks ((H, W) bool, None = not found)."""

    head: np.ndarray | None
    left_lower_arm: np.ndarray | None
    right_lower_arm: np.ndarray | None
    notes: tuple[str, ...] = ()



def _x_overlap(a: np.ndarray, b: np.ndarray, rects: RectCache | None = None) -> float:
    """How much of the narrower of two masks' image column ranges the other's covers (0-1)."""
    xa, _, wa, _ = _rect(a, rects)
    xb, _, wb, _ = _rect(b, rects)
    if min(wa, wb) <= 0:
        return 0.0
    return max(0, min(xa + wa, xb + wb) - max(xa, xb)) / min(wa, wb)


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


def _two_forearms(rest: np.ndarray, px_per_m: float, config: SegmentationConfig,
                  rects: RectCache) -> list[np.ndarray]:
    """The lower arms in what a traced face leaves of a region: the straight strip of a
    forearm's breadth holding most of it, then the one holding most of the remainder (the Hough
    strips of split_crossed). Each pixel goes to the nearer strip's axis segment when within
    SeparationConfig.head_rows_strip_reach of half-breadths of it; the others (upper-arm skin
    below a sleeve, crumbs along the face) are no lower arm: step 6 gives them to the arms
    or trunk they lie on."""
    cfg = config.separation
    ys, xs = _nonzero(rest, rects)
    if xs.size < 20:
        return []
    hw = max(1.5, cfg.crossed_strip_half_width_m * px_per_m)
    ox, oy = xs.mean(), ys.mean()
    fx, fy = xs - ox, ys - oy
    angles = np.deg2rad(np.arange(0.0, 180.0, cfg.crossed_angle_step_deg))
    segs = []
    left = np.ones(xs.size, bool)
    for k in range(2):
        if left.sum() < max(20, config.table_i.noise_area_m2 * px_per_m * px_per_m):
            break
        c, u, inl = _strip_fit(fx[left], fy[left], hw, angles)
        t = (fx[left][inl] - c[0]) * u[0] + (fy[left][inl] - c[1]) * u[1]
        segs.append((c, u, float(np_percentile(t, 1)), float(np_percentile(t, 99))))
        idx = np.flatnonzero(left)
        left[idx[inl]] = False
    if not segs:
        return []
    # Each pixel to the nearer axis (lines, not segments: where one strip's line runs on across
    # the other forearm, that forearm's own line is the nearer), within reach; each strip is
    # then its largest connected piece (a bit of the other forearm where the lines cross is not
    # joined to it), and what the first leaves goes to the second when within its reach.
    reach = cfg.head_rows_strip_reach * hw
    d = np.stack([_line_distance(fx, fy, c, u) for c, u, _, _ in segs])
    near = np.argmin(d, axis=0)
    out = []
    taken = np.zeros(xs.size, bool)
    for k in range(len(segs)):
        sel = ~taken & (d[k] <= reach) & ((near == k) | (k == len(segs) - 1))
        m = _largest_piece(_pixels_mask(rest, ys, xs, sel))
        if m.any():
            out.append(m)
            taken |= m[ys, xs]
    return out


def _largest_piece(mask: np.ndarray) -> np.ndarray:
    """The largest 8-connected piece of a mask (worked on its bounding box)."""
    x, y, w, h = _rect(mask)
    if w == 0:
        return mask
    n, lab, stats, _ = cv2.connectedComponentsWithStats(as_u8(mask[y:y + h, x:x + w]), connectivity=8)
    if n <= 2:
        return mask
    k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    out = np.zeros_like(mask)
    out[y:y + h, x:x + w] = lab == k
    return out


def _remember_region_rect(mask: np.ndarray, box, n_pixels: int, rects: RectCache) -> None:
    """A skin region's box as its mask's bounding box, when it is that (every one of its N_i =
    n_pixels pixels inside it, each of its edges touched: a count on the box costs a fraction
    of a full-frame boundingRect)."""
    x0, y0, x1, y1 = box.x0, box.y0, box.x1, box.y1
    if not (0 <= x0 < x1 <= mask.shape[1] and 0 <= y0 < y1 <= mask.shape[0]):
        return
    crop = mask[y0:y1, x0:x1]
    n = np.count_nonzero(crop)
    if n and n == n_pixels and crop[0].any() and crop[-1].any() \
            and crop[:, 0].any() and crop[:, -1].any():
        rects.remember(mask, (x0, y0, x1 - x0, y1 - y0))


def _touches(mask: np.ndarray, other: np.ndarray, gap_px: float, rects: RectCache | None = None) -> bool:
    """Some of mask lies within gap_px of other."""
    x, y, w, h = _rect(other, rects)
    g = int(math.ceil(gap_px)) + 1
    y0, x0 = max(0, y - g), max(0, x - g)
    sub_o = other[y0:y + h + g, x0:x + w + g]
    sub_m = mask[y0:y + h + g, x0:x + w + g]
    if not sub_m.any():
        return False
    dist = cv2.distanceTransform((~sub_o).view(np.uint8), cv2.DIST_L2, 3)
    return bool((dist[sub_m] <= gap_px).any())


def _end_point_away_from(mask: np.ndarray, other: np.ndarray, rects: RectCache | None = None) -> np.ndarray:
    """Image (x, y) of the end of mask (along its major axis) farther from other's centroid."""
    e0, e1 = _ends(mask, rects=rects)
    ys, xs = _nonzero(other, rects)
    c = np.array([xs.mean(), ys.mean()])
    return e0 if np.hypot(*(e0 - c)) > np.hypot(*(e1 - c)) else e1


def _end_away_from(mask: np.ndarray, other: np.ndarray, rects: RectCache | None = None) -> float:
    """Image x of the end of mask (along its major axis) farther from other's centroid."""
    e0, e1 = _ends(mask, rects=rects)
    ys, xs = _nonzero(other, rects)
    c = np.array([xs.mean(), ys.mean()])
    return float(e0[0] if np.hypot(*(e0 - c)) > np.hypot(*(e1 - c)) else e1[0])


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


def _end_reach(a: np.ndarray, b: np.ndarray, end_fraction: float, rects: RectCache | None = None) -> dict[int, float]:
    """How much more of the crossed region's image-right end than of its image-left end each of
    its two forearm pieces holds (id(mask) -> share right - share left, in [-1, 1]).

    Each hand reaches farther out than the other forearm's elbow (see separate_regions), so
    the region's two extreme ends are the two hands. Forearms stacked in parallel give pieces
    with the same box (each spans the whole region) and a box-centre rule then flips between
    frames; who holds the extreme ends does not.
    """
    xa, xb = _nonzero(a, rects)[1], _nonzero(b, rects)[1]
    if xa.size == 0 or xb.size == 0:
        return {}
    xs = np.concatenate([xa, xb])
    lo, hi = np_percentile(xs, 100 * end_fraction), np_percentile(xs, 100 * (1 - end_fraction))
    n_lo, n_hi = max(1, int((xs <= lo).sum())), max(1, int((xs >= hi).sum()))
    out = {}
    for m, x in ((a, xa), (b, xb)):
        out[id(m)] = float((x >= hi).sum()) / n_hi - float((x <= lo).sum()) / n_lo
    return out


def _lies_across(mask: np.ndarray, midline_x_px: float, reach_px: float, rects: RectCache | None = None) -> bool:
    """Wider than tall and reaching reach_px past the midline on both sides (crossed forearms)."""
    ys, xs = _nonzero(mask, rects)
    if xs.size == 0:
        return False
    width, height = xs.max() - xs.min() + 1, ys.max() - ys.min() + 1
    return bool(width > height and xs.min() <= midline_x_px - reach_px and xs.max() >= midline_x_px + reach_px)


def separate_regions(regions: SkinRegions, *, midline_x_px: float, depth_m: float,
                     intrinsics: CameraIntrinsics,
                     config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG,
                     expected_head_px: tuple[float, float] | None = None,
                     depth_image_m: np.ndarray | None = None) -> HeadAndLowerArms:
    """Paper II-D-1: head and lower arms from the classified skin regions.

    Args:
        regions: classify_skin_regions output.
        midline_x_px: image column of the body midline (upper trunk centre); the person faces
            the camera, so the person's left is the image's right.
        depth_m: the person's depth (for metric tests).
        expected_head_px: where the head should be (image x, y), e.g. below the top of the
            person on the midline. Table I classifies each region on its own; when several
            regions or pieces could be the head, the one nearest this point is (hands clasped
            in front can look like a face by size and shape alone).
        depth_image_m: the frame's (H, W) depth; when given, two forearms of one region are
            first told apart by the depth step where one lies in front of the other
            (SeparationConfig.crossed_depth_split).
    """
    return _separate_regions(regions, midline_x_px, depth_m, intrinsics, config, expected_head_px, depth_image_m)


def _separate_regions(regions: SkinRegions, midline_x_px: float, depth_m: float, intrinsics: CameraIntrinsics,
                      config: SegmentationConfig, expected_head_px: tuple[float, float] | None,
                      depth_image_m: np.ndarray | None = None) -> HeadAndLowerArms:
    cfg = config.separation
    px_per_m = intrinsics.fx / max(depth_m, 0.3)
    notes: list[str] = []
    rects = RectCache()  # (each mask's bounding box, measured once)
    heads: list[np.ndarray] = []
    arms: list[tuple[np.ndarray, bool]] = []  # (mask, from crossed arms)
    doubtful: set[int] = set()  # ids of arm masks taken from head-like regions away from the head
    split_once: set[int] = set()  # ids of head candidates that are already a Case 3b/4 piece

    scores: dict[int, tuple[np.ndarray, float]] = {}  # id -> (mask, headness): pieces are sorted repeatedly

    def headness(m: np.ndarray) -> float:
        hit = scores.get(id(m))
        if hit is None or hit[0] is not m:
            hit = scores[id(m)] = (m, _headness(m, expected_head_px, px_per_m, rects))
        return hit[1]

    def crossed(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Case 3a's two forearms: the one in front and the one behind when a depth step shows
        them (SeparationConfig.crossed_depth_split), else split_crossed's two strips."""
        if cfg.crossed_depth_split and depth_image_m is not None:
            thr = float(kinect_edge_threshold_m(np.array([max(depth_m, 0.3)]), config.foreground)[0])
            res = split_by_depth(mask, depth_image_m, px_per_m, config=cfg, edge_threshold_m=thr,
                                 min_piece_px=config.table_i.noise_area_m2 * px_per_m * px_per_m, rects=rects)
            if res is not None:
                notes.append("Case 3a: the forearm in front and the one behind it, by the depth step")
                return res
        return split_crossed(mask, px_per_m, config=cfg, rects=rects)

    def split_3b(mask: np.ndarray, n_cuts: int) -> list[np.ndarray]:
        pieces = [mask]
        for _ in range(n_cuts):
            pieces.sort(key=lambda m: -int(m.sum()))
            res = split_delaunay(pieces[0], config=cfg, rects=rects)
            if not res:
                notes.append(f"Case {'3b' if n_cuts == 1 else '4'}: {res.reason}")
                break
            pieces = [res[0], res[1]] + pieces[1:]
        return pieces

    def head_and_forearms(mask: np.ndarray, n_arms: int = 2, from_midline: bool = False) -> list[np.ndarray] | None:
        """A region holding the head and n_arms lower arms (a hand at the chin): the face traced
        by rows from the forehead, the rest n_arms forearms (SeparationConfig.head_rows);
        None = no face traced."""
        if not cfg.head_rows:
            return None
        # (from_midline: a Case 1 region with a hand on the head or at the temple, whose top band
        # may be the hand -- the trace starts from the expected head's column, the body midline;
        # a lower-arm region over the face keeps the forehead band's column: with the hand at the
        # chin the midline ran along the face's edge, tuning seed 5 hold 11 at 1.4 m)
        start = expected_head_px[0] if from_midline and expected_head_px is not None else None
        face = trace_face(mask, px_per_m, cfg, None if expected_head_px is None else expected_head_px[1],
                          start_x_px=start)
        if face is None or headness(face) > 2.0:
            return None
        if n_arms == 1:
            arm = _largest_piece(mask & ~face)
            if int(arm.sum()) < config.table_i.noise_area_m2 * px_per_m * px_per_m:
                return None
            if from_midline:
                # (a Case 1 region is the head and that one arm: the rows below the trace's end,
                # the neck down to the collar, are the head's -- given to the upper trunk they
                # turned its yaw, tuning seed 3 hold 5 at 1.3 m: 15.5 deg for 8.1)
                face = mask & ~arm
            heads.append(face)
            arms.append((arm, False))
            notes.append("head traced by rows, 1 lower arm")
            return [face, arm]
        arms_px = _two_forearms(mask & ~face, px_per_m, config, rects)
        if not arms_px:
            return None
        heads.append(face)
        arms.extend((p, False) for p in arms_px)
        notes.append(f"head traced by rows, {len(arms_px)} forearm strip(s)")
        return [face] + arms_px

    def head_and_arms(mask: np.ndarray, n_cuts: int) -> list[np.ndarray]:
        """Separate a region; its most head-like piece is a head candidate, the rest lower arms."""
        if n_cuts == 2 or (cfg.head_rows_case_1 and expected_head_px is not None):
            traced = head_and_forearms(mask, n_cuts, from_midline=n_cuts == 1)
            if traced is not None:
                return traced
        pieces = split_3b(mask, n_cuts)
        pieces.sort(key=headness)
        heads.append(pieces[0])
        arms.extend((p, False) for p in pieces[1:])
        return pieces

    regs = list(regions.regions)
    at_face: set[int] = set()  # ids of lower-arm regions found covering the head position
    strip_pairs: list[tuple[int, int]] = []  # ids of the two strips of a region away from the head
    for r in regs:
        if r.case != "noise":  # (noise regions are not looked at)
            _remember_region_rect(r.mask, r.box, r.n_pixels, rects)
    if expected_head_px is not None and not any(r.case == "head" for r in regs):
        # No region looks like a head on its own, but one reaches where the head is: a hand
        # at the face (Fig. 4a/b) made face + lower arm one elongated region. Separate it.
        for i, r in enumerate(regs):
            if r.case == "lower_arm" and _reaches_head(r.mask, expected_head_px, rects) \
                    and _contains(r.mask, expected_head_px, px_per_m):
                regs[i] = dataclasses.replace(r, case="two_touching")
                at_face.add(id(regs[i]))
                notes.append("lower-arm region covers the head position: separated as Case 3b")
    if expected_head_px is not None and cfg.head_sized_3b_is_head and not any(r.case == "head" for r in regs):
        # Table I's fall-through calls a region just over eq. (1)'s area bound Case 3b; one that
        # fits within the largest head skin region's rectangle and covers the head position is
        # the head (face + neck), not a head and a forearm (SeparationConfig.head_sized_3b_is_head).
        for i, r in enumerate(regs):
            if r.case == "two_touching" and _contains(r.mask, expected_head_px, px_per_m) \
                    and not _too_big_for_a_head(r.mask, intrinsics.fx / max(r.depth_m, 0.3), cfg, rects):
                regs[i] = dataclasses.replace(r, case="head")
                notes.append("Case 3b region no bigger than a head at the head position: the head (Case 1)")
    too_big = {id(r): r.case == "head" and _too_big_for_a_head(r.mask, intrinsics.fx / max(r.depth_m, 0.3), cfg, rects)
               for r in regs}
    # The most head-like region Table I itself calls a head (Case 1 and no bigger than a head):
    # a region or piece scoring far worse than it is not the head (see away_from_head).
    true_heads = [headness(r.mask) for r in regs if r.case == "head" and not too_big[id(r)]] \
        if expected_head_px is not None and cfg.away_head_margin > 0 else []
    best_head = min(true_heads) if true_heads else None

    def away_from_head(masks: list[np.ndarray]) -> bool:
        """No piece is near where the head should be (headness > 2: over ~0.25 m off the
        expected head), or a Case 1 head region elsewhere is more head-like than every piece by
        SeparationConfig.away_head_margin (ours: hands clasped at the chest sat at headness
        1.99-2.01 on alternate frames, a threshold on the distance alone flipped)."""
        if expected_head_px is None:
            return False
        worst = min(headness(p) for p in masks)
        return worst > 2.0 or (best_head is not None and worst > best_head + cfg.away_head_margin)

    for r in regs:
        big = too_big[id(r)]
        if big and away_from_head([r.mask]):
            # Larger than any head and far from where the head is, with a head elsewhere: two
            # lower arms touching (hands clasped), a Case 3b region away from the head (below).
            r = dataclasses.replace(r, case="two_touching")
            notes.append("Case 1 region larger than a head, away from the head: two lower arms touching (3b)")
        if r.case == "head" and big:
            # Table I's Case 1 bounds area, outline and elongation only; a hand laid on the head
            # or at the cheek with the forearm foreshortened can meet all three. Wider or longer
            # than any head skin region: separate it as Case 3b (ours).
            pieces = head_and_arms(r.mask, 1)
            notes.append(f"Case 1 region larger than a head: separated as 3b into {len(pieces)} part(s)")
        elif r.case == "head":
            heads.append(r.mask)
        elif r.case == "lower_arm":
            arms.append((r.mask, False))
        elif r.case == "crossed_arms" and _reaches_head(r.mask, expected_head_px, rects):
            # Crossed arms lie below the shoulders; a Case 3a region that reaches up to the head
            # is a hand at the face resting on the other arm (Fig. 4a): separate it as 3b twice.
            pieces = head_and_arms(r.mask, 2)
            notes.append(f"Case 3a region reaches the head: separated as 3b into {len(pieces)} parts")
        elif r.case == "crossed_arms":
            a, b = crossed(r.mask)
            arms += [(a, True), (b, True)]
            notes.append("Case 3a split into two forearm strips")
        elif r.case in ("two_touching", "all_three"):
            label = "3b" if r.case == "two_touching" else "4"
            pieces = split_3b(r.mask, 1 if label == "3b" else 2)
            away = away_from_head(pieces)
            extra = None if away else _three_parts(pieces, r, intrinsics, config, headness, rects)
            if not away and cfg.head_rows and (label == "4" or id(r) in at_face or extra is not None):
                # the head and both lower arms (a hand at the chin on the other forearm), or a
                # lower arm over the face: the face by rows, not by necks (SeparationConfig.head_rows)
                n_arms = 1 if id(r) in at_face and extra is None else 2
                if head_and_forearms(r.mask, n_arms) is not None:
                    continue
            if len(pieces) == 2 and away and cfg.two_arms_even_split:
                # No piece of it is near the head: two lower arms touching (hands clasped).
                # Cut at the neck dividing it most evenly (the wrist, the hands' meeting point
                # and a re-joined gap are all necks of about the same concavity; the first best
                # one changed from frame to frame).
                if cfg.two_arms_strips:
                    pieces = list(split_crossed(r.mask, px_per_m, config=cfg, rects=rects,
                                                fit_max_points=cfg.two_arms_fit_max_points))
                    strip_pairs.append((id(pieces[0]), id(pieces[1])))
                else:
                    res = split_delaunay(r.mask, config=cfg, even=True, rects=rects)
                    if res:
                        pieces = [res[0], res[1]]
            pieces.sort(key=headness)
            if label == "3b" and extra is not None:
                # Table I's area bounds between Cases 3b and 4 are one region's pixels at its
                # median depth, which a forearm held in front pulls nearer: a face, a hand at the
                # chin and the other forearm under it can pass as 3b. A head piece larger than
                # any head, or a lower-arm piece larger than any lower arm (Case 2's own area
                # bound), is two parts (_three_parts): cut once more (Case 4).
                head_p, arm_p = pieces
                if extra == "head":
                    more = split_3b(head_p, 1)
                    if len(more) == 2:
                        pieces = more + [arm_p]
                        label = "4"
                else:
                    more = split_3b(arm_p, 1)
                    if len(more) == 2:
                        pieces = [head_p] + more
                        label = "4"
                pieces.sort(key=headness)
            heads.append(pieces[0])  # (unsplittable: one part after all, judged with the head candidates below)
            arms.extend((p, False) for p in pieces[1:])
            if len(pieces) == 1:
                continue
            if away:
                # not a face with a hand, but two lower arms touching or skin elsewhere (knees,
                # skin-coloured cloth) -- doubtful lower arms. Its head-like piece is already one
                # of the parts Table I counts: it is not split again below (a second neck search
                # on a piece of two clasped forearms found a neck on some frames, none on others).
                doubtful.update(id(p) for p in pieces[1:])
                split_once.add(id(pieces[0]))
            notes.append(f"Case {label} split into {len(pieces)} parts")
    head = None
    if heads:
        heads.sort(key=headness)
        head = heads[0]
        if expected_head_px is not None and headness(head) > 2.0:
            arms.append((head, False))  # nothing near where the head should be
            head = None
            notes.append("no skin region near the head position")
        for extra in heads[1:]:
            # A second head-like region is not the head: two lower arms touching (hands
            # clasped) or one lower arm.
            pieces = [extra] if id(extra) in split_once else split_3b(extra, 1)
            arms += [(p, False) for p in pieces]
            doubtful.update(id(p) for p in pieces)
            notes.append(f"head-like region away from the head taken as {len(pieces)} lower arm(s)")
    if len(arms) == 1 and not arms[0][1] \
            and _lies_across(arms[0][0], midline_x_px, px_per_m * cfg.crossed_straddle_m, rects):
        a, b = crossed(arms[0][0])
        arms = [(a, True), (b, True)]
        notes.append("lone lower-arm region across the body: crossed arms, Case 3a split into two forearm strips")
    if len(arms) > 2:
        # Regions Table I itself classed as lower arms (or their splits) before head-like
        # regions away from the head: bare knees or skin-coloured trousers look like that too,
        # and are often larger than a forearm at the same depth.
        arms.sort(key=lambda t: (id(t[0]) in doubtful, -int(t[0].sum())))
        notes.append(f"{len(arms) - 2} extra lower-arm region(s) ignored")
        arms = arms[:2]
    if len(arms) == 2 and not any(c for _, c in arms) and cfg.two_arms_overlap_crossed > 0 \
            and {id(arms[0][0]), id(arms[1][0])} in [set(p) for p in strip_pairs] \
            and all(_rect(m, rects)[2] > _rect(m, rects)[3] for m, _ in arms) \
            and _x_overlap(arms[0][0], arms[1][0], rects) >= cfg.two_arms_overlap_crossed:
        # The two strips of one region away from the head both lie across the body (wider than
        # tall), one above the other (a hand grasping the other elbow, forearms stacked): crossed forearms, each hand
        # beyond the other's elbow -- sided as Case 3a is (who holds each end), not by their
        # more lateral ends, which are the hands there.
        arms = [(m, True) for m, _ in arms]
        notes.append("two lower arms touching lie stacked across the body: sided as crossed arms")
    pair = [m for m, crossed in arms if crossed]
    reach = _end_reach(pair[0], pair[1], cfg.crossed_end_fraction, rects) if len(pair) == 2 else {}
    sided = []
    elbows: dict[int, np.ndarray] = {}
    for m, crossed in arms:
        if crossed and id(m) in reach:
            # (see below) the forearm holding more of the region's image-right end is the
            # person's RIGHT one; mirrored as the box rule is.
            ex = midline_x_px - reach[id(m)] * px_per_m
        elif crossed:
            # Crossed forearms (split whole by split_crossed) each run from their own elbow to
            # a hand that holds or tucks round the other arm at the body's outer edge, while
            # crossing draws the elbows in: each hand reaches farther out than the other
            # forearm's elbow end, so the forearm lying more to the image right is the person's
            # RIGHT one (it is mirrored below). Seen on every crossed / grasp-elbow hold of the
            # synthetic sets (seeds 7, 23); the halves of the paper's major-axis cut gave no
            # consistent answer (the session-1 rule, the reverse, was wrong on all of them).
            xs = _nonzero(m, rects)[1]
            ex = -(0.5 * (xs.min() + xs.max()) - midline_x_px) + midline_x_px
        else:
            elbows[id(m)] = elbow_end(m, midline_x_px, px_per_m, rects=rects)
            ex = elbows[id(m)][0]
        sided.append((ex - midline_x_px, m))
    if cfg.upper_arm_trim:
        crossed_ids = {id(m) for m, crossed in arms if crossed}
        sided = [(e, m if id(m) in crossed_ids
                  else trim_upper_arm_skin(m, midline_x_px, px_per_m, cfg, elbow_px=elbows.get(id(m)), rects=rects))
                 for e, m in sided]
    left = right = None
    if len(sided) == 2 and head is not None and cfg.hand_at_head_sides and not any(c for _, c in arms):
        at_head = [_touches(m, head, cfg.hand_at_head_gap_m * px_per_m, rects) for _, m in sided]
        if at_head[0] != at_head[1]:
            # One hand is at the head (chin, cheek, crown): that forearm's elbow is its end
            # away from the head, on its own side of the body, below the shoulder it hangs
            # from. The other forearm can lie across the body, its hand tucked beyond its own
            # elbow (hand to chin with the other arm under the elbow), where "the more lateral
            # end is the elbow" picks the hand: it takes the other side.
            k = 0 if at_head[0] else 1
            elbow_pt = _end_point_away_from(sided[k][1], head, rects)
            e = elbow_pt[0] - midline_x_px
            e_other = sided[1 - k][0]
            outside_px = cfg.hand_at_head_elbow_outside_m * px_per_m
            o0, o1 = _ends(sided[1 - k][1])
            d0, d1 = np.hypot(*(o0 - elbow_pt)), np.hypot(*(o1 - elbow_pt))
            supported = min(d0, d1) <= cfg.hand_at_head_support_gap_m * px_per_m
            if supported:
                # The other hand holds this forearm's elbow (hand to chin on the other arm,
                # Fig. 4a): the other forearm's elbow is its end away from there, and decides
                # (this elbow rests in front of the chest, reached from either side).
                e_other = (o1 if d0 < d1 else o0)[0] - midline_x_px
            if supported and e_other != 0:
                e = -e_other
            elif abs(e) < outside_px <= abs(e_other):
                # That end lies in front of the chest, where a forearm raised to the chin can
                # bring its elbow from either side (resting on the other hand, it crosses the
                # midline); the other forearm's elbow end lies beside the chest, where only its
                # own upper arm hangs: that one decides.
                e = -e_other
            sided[k] = (e, sided[k][1])
            sided[1 - k] = (-e, sided[1 - k][1])
    if len(sided) == 2:
        sided.sort(key=lambda t: t[0])
        right, left = sided[0][1], sided[1][1]  # image left = person's right
    elif len(sided) == 1:
        if sided[0][0] >= 0:
            left = sided[0][1]
        else:
            right = sided[0][1]
    return HeadAndLowerArms(head, left, right, tuple(notes))
