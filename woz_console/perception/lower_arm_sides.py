"""Paper II-D-1 (ours): which of the separated lower arms is the person's left and which the right, from the skin alone."""

from __future__ import annotations

import math

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.delaunay_split import RectCache, _rect
from woz_console.perception.elbow_trim import _ends, _nonzero, elbow_end, trim_upper_arm_skin
from woz_console.perception.partial_sort import np_percentile
from woz_console.perception.segmentation_config import SeparationConfig


def _x_overlap(a: np.ndarray, b: np.ndarray, rects: RectCache | None = None) -> float:
    """How much of the narrower of two masks' image column ranges the other's covers (0-1)."""
    xa, _, wa, _ = _rect(a, rects)
    xb, _, wb, _ = _rect(b, rects)
    if min(wa, wb) <= 0:
        return 0.0
    return max(0, min(xa + wa, xb + wb) - max(xa, xb)) / min(wa, wb)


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


def _end_reach(a: np.ndarray, b: np.ndarray, end_fraction: float, rects: RectCache | None = None) -> dict[int, float]:
    """How much more of the crossed region's image-right end than of its image-left end each of
    its two forearm pieces holds (id(mask) -> share right - share left, in [-1, 1]).

    Each hand reaches farther out than the other forearm's elbow (see side_lower_arms), so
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


def _end_point_m(mask: np.ndarray, end_px: np.ndarray, depth_image_m: np.ndarray, radius_px: int,
                 intrinsics: CameraIntrinsics) -> np.ndarray | None:
    """Camera-frame (x, y, z) metres of a region's end: the median depth of its pixels within
    radius_px of the end point (None without a valid depth there)."""
    h, w = mask.shape
    x, y = int(round(end_px[0])), int(round(end_px[1]))
    y0, y1 = max(0, y - radius_px), min(h, y + radius_px + 1)
    x0, x1 = max(0, x - radius_px), min(w, x + radius_px + 1)
    z = depth_image_m[y0:y1, x0:x1][mask[y0:y1, x0:x1]]
    z = z[np.isfinite(z) & (z > 0)]
    if z.size == 0:
        return None
    zm = float(np.median(z))
    return np.array([(end_px[0] - intrinsics.cx) * zm / intrinsics.fx,
                     (end_px[1] - intrinsics.cy) * zm / intrinsics.fy, zm])


def reaching_elbow_end(mask: np.ndarray, depth_image_m: np.ndarray | None, intrinsics: CameraIntrinsics | None,
                       px_per_m: float, cfg: SeparationConfig, person_depth_m: float,
                       rects: RectCache | None = None,
                       ends: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray | None:
    """The elbow end (image x, y) of a forearm pointing at the camera, or None.

    A forearm whose line between its two ends leaves the image plane by more than
    SeparationConfig.reach_elbow_min_deg, its nearer end at least reach_hand_front_min_m in
    front of the person's depth, reaches forwards (towards the robot): its hand is the nearer
    end and its elbow the farther one, at the body's side of the reach. There "the more lateral
    end" (elbow_end) can be the hand: a hand reaching across the midline lies farther out than
    its elbow (tuning seed 17 hold 8). (A hand on the head or hip can lie behind its elbow,
    the forearm as steep, but not in front of the body.) ends: _ends(mask) when the caller has them.
    """
    if cfg.reach_elbow_min_deg <= 0 or depth_image_m is None or intrinsics is None:
        return None
    e0, e1 = _ends(mask, rects=rects) if ends is None else ends
    r = max(2, int(round(cfg.reach_end_radius_m * px_per_m)))
    p0 = _end_point_m(mask, e0, depth_image_m, r, intrinsics)
    p1 = _end_point_m(mask, e1, depth_image_m, r, intrinsics)
    if p0 is None or p1 is None:
        return None
    d = p1 - p0
    if math.degrees(math.atan2(abs(d[2]), math.hypot(d[0], d[1]))) <= cfg.reach_elbow_min_deg \
            or min(p0[2], p1[2]) > person_depth_m - cfg.reach_hand_front_min_m:
        return None
    return e0 if p0[2] > p1[2] else e1


def side_lower_arms(arms: list[tuple[np.ndarray, bool]], head: np.ndarray | None,
                    strip_pairs: list[tuple[int, int]], *, midline_x_px: float, px_per_m: float,
                    cfg: SeparationConfig, rects: RectCache,
                    notes: list[str], depth_image_m: np.ndarray | None = None,
                    intrinsics: CameraIntrinsics | None = None,
                    person_depth_m: float = 0.0) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The person's (left, right) lower arm among at most two separated pieces.

    arms: (mask, from crossed arms) pairs; strip_pairs: ids of the two forearm strips of one
    region away from the head (two lower arms touching). The person faces the camera, so the
    person's left is the image's right. Upper-arm skin below a sleeve is trimmed here
    (SeparationConfig.upper_arm_trim); notes are appended to. depth_image_m / intrinsics /
    person_depth_m: the frame's depth and the person's, for a forearm reaching at the camera
    (reaching_elbow_end; without them, off).
    """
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
    reaching = False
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
            ends = _ends(m, rects=rects)
            reach_elbow = reaching_elbow_end(m, depth_image_m, intrinsics, px_per_m, cfg, person_depth_m, rects, ends)
            if reach_elbow is not None:
                reaching = True
                notes.append("a forearm reaches at the camera: its elbow is its farther end")
            elbows[id(m)] = elbow_end(m, midline_x_px, px_per_m, rects=rects, ends=ends) \
                if reach_elbow is None else reach_elbow
            ex = elbows[id(m)][0]
        sided.append((ex - midline_x_px, m))
    if cfg.upper_arm_trim:
        crossed_ids = {id(m) for m, crossed in arms if crossed}
        sided = [(e, m if id(m) in crossed_ids
                  else trim_upper_arm_skin(m, midline_x_px, px_per_m, cfg, elbow_px=elbows.get(id(m)), rects=rects))
                 for e, m in sided]
    left = right = None
    if len(sided) == 2 and head is not None and cfg.hand_at_head_sides and not any(c for _, c in arms) \
            and not reaching:
        # (A forearm pointing at the camera can overlap the face in the image while its hand is
        # far in front of it: its depth, not its touching the head, says where its elbow is.)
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
    return left, right
