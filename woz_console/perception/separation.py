"""Paper II-D-1, step 5: separate touching skin regions (3a major axis, 3b/4 Delaunay necks) into head and lower arms."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.delaunay_split import RectCache, _rect, split_delaunay
from woz_console.perception.elbow_trim import _nonzero
from woz_console.perception.forearm_strips import (_line_distance, _pixels_mask, _strip_fit, split_by_depth,
                                                   split_crossed)
from woz_console.perception.head_rows import trace_face
from woz_console.perception.kinect_noise import kinect_edge_threshold_m
from woz_console.perception.lower_arm_sides import side_lower_arms
from woz_console.perception.mask_views import as_u8
from woz_console.perception.partial_sort import np_percentile
from woz_console.perception.region_shapes import (NEAR_HEAD_HEADNESS, _contains, _headness, _lies_across,
                                                  _reaches_head, _three_parts, _too_big_for_a_head)
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig
from woz_console.perception.types import SkinRegions


@dataclass(frozen=True, eq=False)
class HeadAndLowerArms:
    """The head and the person's left/right lower arm masks ((H, W) bool, None = not found)."""

    head: np.ndarray | None
    left_lower_arm: np.ndarray | None
    right_lower_arm: np.ndarray | None
    notes: tuple[str, ...] = ()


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
    return _Separation(midline_x_px, depth_m, intrinsics, config, expected_head_px, depth_image_m).run(regions)


class _Separation:
    """One frame's separation: the head candidates and lower arms found so far, and the
    per-frame caches (masks' boxes, head-likeness scores) every step shares."""

    def __init__(self, midline_x_px: float, depth_m: float, intrinsics: CameraIntrinsics,
                 config: SegmentationConfig, expected_head_px: tuple[float, float] | None,
                 depth_image_m: np.ndarray | None) -> None:
        self.midline_x_px, self.depth_m, self.intrinsics = midline_x_px, depth_m, intrinsics
        self.config, self.cfg = config, config.separation
        self.expected_head_px, self.depth_image_m = expected_head_px, depth_image_m
        self.px_per_m = intrinsics.fx / max(depth_m, 0.3)
        self.notes: list[str] = []
        self.rects = RectCache()  # (each mask's bounding box, measured once)
        self.heads: list[np.ndarray] = []
        self.arms: list[tuple[np.ndarray, bool]] = []  # (mask, from crossed arms)
        self.doubtful: set[int] = set()  # ids of arm masks taken from head-like regions away from the head
        self.split_once: set[int] = set()  # ids of head candidates that are already a Case 3b/4 piece
        self.scores: dict[int, tuple[np.ndarray, float]] = {}  # id -> (mask, headness): pieces are sorted repeatedly
        self.at_face: set[int] = set()  # ids of lower-arm regions found covering the head position
        self.strip_pairs: list[tuple[int, int]] = []  # ids of the two strips of a region away from the head
        self.best_head: float | None = None

    def headness(self, m: np.ndarray) -> float:
        hit = self.scores.get(id(m))
        if hit is None or hit[0] is not m:
            hit = self.scores[id(m)] = (m, _headness(m, self.expected_head_px, self.px_per_m, self.rects))
        return hit[1]

    def crossed(self, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Case 3a's two forearms: the one in front and the one behind when a depth step shows
        them (SeparationConfig.crossed_depth_split), else split_crossed's two strips."""
        cfg, px_per_m = self.cfg, self.px_per_m
        if cfg.crossed_depth_split and self.depth_image_m is not None:
            thr = float(kinect_edge_threshold_m(np.array([max(self.depth_m, 0.3)]), self.config.foreground)[0])
            res = split_by_depth(mask, self.depth_image_m, px_per_m, config=cfg, edge_threshold_m=thr,
                                 min_piece_px=self.config.table_i.noise_area_m2 * px_per_m * px_per_m,
                                 rects=self.rects)
            if res is not None:
                self.notes.append("Case 3a: the forearm in front and the one behind it, by the depth step")
                return res
        return split_crossed(mask, px_per_m, config=cfg, rects=self.rects)

    def split_3b(self, mask: np.ndarray, n_cuts: int) -> list[np.ndarray]:
        pieces = [mask]
        for _ in range(n_cuts):
            pieces.sort(key=lambda m: -int(m.sum()))
            res = split_delaunay(pieces[0], config=self.cfg, rects=self.rects)
            if not res:
                self.notes.append(f"Case {'3b' if n_cuts == 1 else '4'}: {res.reason}")
                break
            pieces = [res[0], res[1]] + pieces[1:]
        return pieces

    def head_and_forearms(self, mask: np.ndarray, n_arms: int = 2,
                          from_midline: bool = False) -> list[np.ndarray] | None:
        """A region holding the head and n_arms lower arms (a hand at the chin): the face traced
        by rows from the forehead, the rest n_arms forearms (SeparationConfig.head_rows);
        None = no face traced."""
        cfg, px_per_m, expected_head_px = self.cfg, self.px_per_m, self.expected_head_px
        if not cfg.head_rows:
            return None
        # (from_midline: a Case 1 region with a hand on the head or at the temple, whose top band
        # may be the hand -- the trace starts from the expected head's column, the body midline;
        # a lower-arm region over the face keeps the forehead band's column: with the hand at the
        # chin the midline ran along the face's edge, tuning seed 5 hold 11 at 1.4 m)
        start = expected_head_px[0] if from_midline and expected_head_px is not None else None
        face = trace_face(mask, px_per_m, cfg, None if expected_head_px is None else expected_head_px[1],
                          start_x_px=start)
        if face is None or self.headness(face) > NEAR_HEAD_HEADNESS:
            return None
        if n_arms == 1:
            arm = _largest_piece(mask & ~face)
            if int(arm.sum()) < self.config.table_i.noise_area_m2 * px_per_m * px_per_m:
                return None
            if from_midline:
                # (a Case 1 region is the head and that one arm: the rows below the trace's end,
                # the neck down to the collar, are the head's -- given to the upper trunk they
                # turned its yaw, tuning seed 3 hold 5 at 1.3 m: 15.5 deg for 8.1)
                face = mask & ~arm
            self.heads.append(face)
            self.arms.append((arm, False))
            self.notes.append("head traced by rows, 1 lower arm")
            return [face, arm]
        arms_px = _two_forearms(mask & ~face, px_per_m, self.config, self.rects)
        if not arms_px:
            return None
        self.heads.append(face)
        self.arms.extend((p, False) for p in arms_px)
        self.notes.append(f"head traced by rows, {len(arms_px)} forearm strip(s)")
        return [face] + arms_px

    def head_and_arms(self, mask: np.ndarray, n_cuts: int) -> list[np.ndarray]:
        """Separate a region; its most head-like piece is a head candidate, the rest lower arms."""
        if n_cuts == 2 or (self.cfg.head_rows_case_1 and self.expected_head_px is not None):
            traced = self.head_and_forearms(mask, n_cuts, from_midline=n_cuts == 1)
            if traced is not None:
                return traced
        pieces = self.split_3b(mask, n_cuts)
        pieces.sort(key=self.headness)
        self.heads.append(pieces[0])
        self.arms.extend((p, False) for p in pieces[1:])
        return pieces

    def away_from_head(self, masks: list[np.ndarray]) -> bool:
        """No piece is near where the head should be (headness > NEAR_HEAD_HEADNESS: over ~0.25 m
        off the expected head), or a Case 1 head region elsewhere is more head-like than every piece by
        SeparationConfig.away_head_margin (ours: hands clasped at the chest sat at headness
        1.99-2.01 on alternate frames, a threshold on the distance alone flipped)."""
        if self.expected_head_px is None:
            return False
        worst = min(self.headness(p) for p in masks)
        return worst > NEAR_HEAD_HEADNESS or (self.best_head is not None
                                              and worst > self.best_head + self.cfg.away_head_margin)

    def reclassify(self, regs: list) -> dict[int, bool]:
        """Table I's cases revised where the head position shows them wrong (regs edited in
        place); returns id(region) -> a Case 1 region larger than any head."""
        cfg, expected_head_px, px_per_m, rects = self.cfg, self.expected_head_px, self.px_per_m, self.rects
        intrinsics = self.intrinsics
        for r in regs:
            if r.case != "noise":  # (noise regions are not looked at)
                _remember_region_rect(r.mask, r.box, r.n_pixels, rects)
        if expected_head_px is not None and not any(r.case == "head" and self.headness(r.mask) <= NEAR_HEAD_HEADNESS
                                                    for r in regs):
            # No region near the head position looks like a head on its own, but one reaches
            # where the head is: a hand at the face (Fig. 4a/b) made face + lower arm one
            # elongated region. Separate it. (A Case 1 region away from the head -- the other
            # forearm across the chest, compact at 3.4 m -- is not the head: pick_head takes it
            # as a lower arm; tuning seed 12 --poses 30 hold 23, hand to chin, had no head on
            # 125 of its 180 frames and a face + forearm box as the lower arm.)
            for i, r in enumerate(regs):
                if r.case == "lower_arm" and _reaches_head(r.mask, expected_head_px, rects) \
                        and _contains(r.mask, expected_head_px, px_per_m):
                    regs[i] = dataclasses.replace(r, case="two_touching")
                    self.at_face.add(id(regs[i]))
                    self.notes.append("lower-arm region covers the head position: separated as Case 3b")
        if expected_head_px is not None and cfg.head_sized_3b_is_head and not any(r.case == "head" for r in regs):
            # Table I's fall-through calls a region just over eq. (1)'s area bound Case 3b; one that
            # fits within the largest head skin region's rectangle and covers the head position is
            # the head (face + neck), not a head and a forearm (SeparationConfig.head_sized_3b_is_head).
            for i, r in enumerate(regs):
                if r.case == "two_touching" and _contains(r.mask, expected_head_px, px_per_m) \
                        and not _too_big_for_a_head(r.mask, intrinsics.fx / max(r.depth_m, 0.3), cfg, rects):
                    regs[i] = dataclasses.replace(r, case="head")
                    self.notes.append("Case 3b region no bigger than a head at the head position: the head (Case 1)")
        too_big = {id(r): r.case == "head"
                   and _too_big_for_a_head(r.mask, intrinsics.fx / max(r.depth_m, 0.3), cfg, rects)
                   for r in regs}
        # The most head-like region Table I itself calls a head (Case 1 and no bigger than a head):
        # a region or piece scoring far worse than it is not the head (see away_from_head).
        true_heads = [self.headness(r.mask) for r in regs if r.case == "head" and not too_big[id(r)]] \
            if expected_head_px is not None and cfg.away_head_margin > 0 else []
        self.best_head = min(true_heads) if true_heads else None
        return too_big

    def region(self, r, big: bool) -> None:
        """One skin region by its (revised) Table I case."""
        if big and self.away_from_head([r.mask]):
            # Larger than any head and far from where the head is, with a head elsewhere: two
            # lower arms touching (hands clasped), a Case 3b region away from the head (below).
            r = dataclasses.replace(r, case="two_touching")
            self.notes.append("Case 1 region larger than a head, away from the head: two lower arms touching (3b)")
        if r.case == "head" and big:
            # Table I's Case 1 bounds area, outline and elongation only; a hand laid on the head
            # or at the cheek with the forearm foreshortened can meet all three. Wider or longer
            # than any head skin region: separate it as Case 3b (ours).
            pieces = self.head_and_arms(r.mask, 1)
            self.notes.append(f"Case 1 region larger than a head: separated as 3b into {len(pieces)} part(s)")
        elif r.case == "head":
            self.heads.append(r.mask)
        elif r.case == "lower_arm":
            self.arms.append((r.mask, False))
        elif r.case == "crossed_arms" and _reaches_head(r.mask, self.expected_head_px, self.rects):
            # Crossed arms lie below the shoulders; a Case 3a region that reaches up to the head
            # is a hand at the face resting on the other arm (Fig. 4a): separate it as 3b twice.
            pieces = self.head_and_arms(r.mask, 2)
            self.notes.append(f"Case 3a region reaches the head: separated as 3b into {len(pieces)} parts")
        elif r.case == "crossed_arms":
            a, b = self.crossed(r.mask)
            self.arms += [(a, True), (b, True)]
            self.notes.append("Case 3a split into two forearm strips")
        elif r.case in ("two_touching", "all_three"):
            self.touching(r)

    def touching(self, r) -> None:
        """Case 3b (two touching) or 4 (all three): cut at necks, the face by rows when it holds
        the head, two forearm strips when away from the head."""
        cfg, px_per_m, rects, config = self.cfg, self.px_per_m, self.rects, self.config
        headness = self.headness
        label = "3b" if r.case == "two_touching" else "4"
        pieces = self.split_3b(r.mask, 1 if label == "3b" else 2)
        away = self.away_from_head(pieces)
        extra = None if away else _three_parts(pieces, r, self.intrinsics, config, headness, rects)
        if not away and cfg.head_rows and (label == "4" or id(r) in self.at_face or extra is not None):
            # the head and both lower arms (a hand at the chin on the other forearm), or a
            # lower arm over the face: the face by rows, not by necks (SeparationConfig.head_rows)
            n_arms = 1 if id(r) in self.at_face and extra is None else 2
            if self.head_and_forearms(r.mask, n_arms) is not None:
                return
        if len(pieces) == 2 and away and cfg.two_arms_even_split:
            # No piece of it is near the head: two lower arms touching (hands clasped).
            # Cut at the neck dividing it most evenly (the wrist, the hands' meeting point
            # and a re-joined gap are all necks of about the same concavity; the first best
            # one changed from frame to frame).
            if cfg.two_arms_strips:
                pieces = list(split_crossed(r.mask, px_per_m, config=cfg, rects=rects,
                                            fit_max_points=cfg.two_arms_fit_max_points))
                self.strip_pairs.append((id(pieces[0]), id(pieces[1])))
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
                more = self.split_3b(head_p, 1)
                if len(more) == 2:
                    pieces = more + [arm_p]
                    label = "4"
            else:
                more = self.split_3b(arm_p, 1)
                if len(more) == 2:
                    pieces = [head_p] + more
                    label = "4"
            pieces.sort(key=headness)
        self.heads.append(pieces[0])  # (unsplittable: one part after all, judged with the head candidates below)
        self.arms.extend((p, False) for p in pieces[1:])
        if len(pieces) == 1:
            return
        if away:
            # not a face with a hand, but two lower arms touching or skin elsewhere (knees,
            # skin-coloured cloth) -- doubtful lower arms. Its head-like piece is already one
            # of the parts Table I counts: it is not split again below (a second neck search
            # on a piece of two clasped forearms found a neck on some frames, none on others).
            self.doubtful.update(id(p) for p in pieces[1:])
            self.split_once.add(id(pieces[0]))
        self.notes.append(f"Case {label} split into {len(pieces)} parts")

    def pick_head(self) -> np.ndarray | None:
        """The most head-like candidate near the head position; the others are lower arms."""
        head = None
        if self.heads:
            self.heads.sort(key=self.headness)
            head = self.heads[0]
            if self.expected_head_px is not None and self.headness(head) > 2.0:
                self.arms.append((head, False))  # nothing near where the head should be
                head = None
                self.notes.append("no skin region near the head position")
            for extra in self.heads[1:]:
                # A second head-like region is not the head: two lower arms touching (hands
                # clasped) or one lower arm -- one when a lower arm is found elsewhere (the
                # person has two: its Delaunay neck, the wrist on some frames and none on
                # others, made its boxes jump; tuning seed 12 --poses 30 hold 23).
                whole = id(extra) in self.split_once or len(self.arms) >= 1
                pieces = [extra] if whole else self.split_3b(extra, 1)
                self.arms += [(p, False) for p in pieces]
                self.doubtful.update(id(p) for p in pieces)
                self.notes.append(f"head-like region away from the head taken as {len(pieces)} lower arm(s)")
        return head

    def two_lower_arms(self) -> None:
        """A lone lower arm across the body is crossed arms; of more than two, the two likeliest."""
        cfg, arms = self.cfg, self.arms
        if len(arms) == 1 and not arms[0][1] \
                and _lies_across(arms[0][0], self.midline_x_px, self.px_per_m * cfg.crossed_straddle_m, self.rects):
            a, b = self.crossed(arms[0][0])
            self.arms = arms = [(a, True), (b, True)]
            self.notes.append("lone lower-arm region across the body: crossed arms, "
                              "Case 3a split into two forearm strips")
        if len(arms) > 2:
            # Regions Table I itself classed as lower arms (or their splits) before head-like
            # regions away from the head: bare knees or skin-coloured trousers look like that too,
            # and are often larger than a forearm at the same depth.
            arms.sort(key=lambda t: (id(t[0]) in self.doubtful, -int(t[0].sum())))
            self.notes.append(f"{len(arms) - 2} extra lower-arm region(s) ignored")
            self.arms = arms[:2]

    def run(self, regions: SkinRegions) -> HeadAndLowerArms:
        regs = list(regions.regions)
        too_big = self.reclassify(regs)
        for r in regs:
            self.region(r, too_big[id(r)])
        head = self.pick_head()
        self.two_lower_arms()
        left, right = side_lower_arms(self.arms, head, self.strip_pairs, midline_x_px=self.midline_x_px,
                                      px_per_m=self.px_per_m, cfg=self.cfg, rects=self.rects, notes=self.notes,
                                      depth_image_m=self.depth_image_m, intrinsics=self.intrinsics,
                                      person_depth_m=self.depth_m)
        return HeadAndLowerArms(head, left, right, tuple(self.notes))
