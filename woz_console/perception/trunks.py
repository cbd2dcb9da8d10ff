"""Paper II-D-2, step 6: upper/lower trunk between shoulders, waist and hips; lower body; upper arms (3D heights)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.body import PartLabel
from kinect_io.frames import RGBDFrame
from woz_console.perception import anthropometry as anth
from woz_console.perception.mask_views import as_u8
from woz_console.perception.partial_sort import np_median, np_percentile
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig
from woz_console.perception.separation import HeadAndLowerArms
from woz_console.perception.types import Box, Initialisation


@dataclass(frozen=True, eq=False)
class BodyGeometry:
    """Per-pixel geometry of a crop: height along up_cam and lateral coordinate (metres).

    heights_m / lateral_m: (h, w) float32 for the crop at (y0, x0); NaN where there is no depth.
    lateral is along the horizontal direction closest to camera +x (image right).
    depth_m: the crop's depth, C-contiguous (flat indices into all three agree); None when
    built by hand (segment_trunks then takes it from the frame).
    """

    y0: int
    x0: int
    heights_m: np.ndarray
    lateral_m: np.ndarray
    depth_m: np.ndarray | None = None


_RAY_GRIDS: dict = {}  # (shape, intrinsics, up) -> full-frame (up . ray, lateral . ray) grids


def _ray_grids(shape: tuple[int, int], intr, up_cam: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) float32 up . ray and lateral . ray for pixel rays with z = 1, per frame size,
    intrinsics and up vector (the initialisation's: the same frame after frame, so kept)."""
    key = (shape, intr, tuple(float(v) for v in up_cam))
    grids = _RAY_GRIDS.get(key)
    if grids is None:
        up = np.asarray(up_cam, float)
        lat = np.array([1.0, 0.0, 0.0]) - up[0] * up
        lat /= np.linalg.norm(lat)
        ru = ((np.arange(0, shape[1], dtype=np.float32) - intr.cx) / intr.fx)[None, :]
        rv = ((np.arange(0, shape[0], dtype=np.float32) - intr.cy) / intr.fy)[:, None]
        # (formed in float64, then kept as float32: a height is then one float32 product, within
        # an ulp (~0.2 um at 2 m) of the float64 product rounded -- at the cost of one float32 pass)
        grids = ((up[0] * ru + up[1] * rv + up[2]).astype(np.float32),
                 (lat[0] * ru + lat[1] * rv + lat[2]).astype(np.float32))
        if len(_RAY_GRIDS) >= 4:
            _RAY_GRIDS.clear()
        _RAY_GRIDS[key] = grids
    return grids


def body_geometry(frame: RGBDFrame, box: Box, up_cam: tuple[float, float, float]) -> BodyGeometry:
    z = np.ascontiguousarray(frame.depth_m[box.y0:box.y1, box.x0:box.x1])
    up_ray, lat_ray = _ray_grids(frame.depth_m.shape, frame.intrinsics, up_cam)
    sl = (slice(box.y0, box.y1), slice(box.x0, box.x1))
    zz = np.where(z > 0, z, np.float32(np.nan)).astype(np.float32, copy=False)  # (one pass: NaN where no depth)
    heights = np.multiply(zz, up_ray[sl])
    lateral = np.multiply(zz, lat_ray[sl])
    return BodyGeometry(box.y0, box.x0, heights, lateral, z)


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


def _front_points(z: np.ndarray, a: np.ndarray, b: np.ndarray, cfg,
                  grow_m: float | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Which trunk points are nearer than the trunk's own front surface (arms across the chest).

    z, a, b: (N,) float64 depth, lateral and height of the trunk's points (depth > 0), in
    image order. The surface: depth as a quadratic in (lateral, height), fitted by least
    squares and refitted on the points not in front of it (arm points only ever lie in front,
    so the trimming is one-sided; with TrunkConfig.front_fit_trim_behind the refits also leave
    out points further behind it than the arm threshold: a hand behind the back). Returns ((N,) bool in front by more than the threshold,
    (N,) bool in front by more than the trunk's own scatter TrunkConfig.front_grow_m + sigma(z),
    or None when that is off; grow_m, when given, stands for front_grow_m).
    """
    n = len(z)
    none = np.zeros(n, bool)
    if n < 60:
        return none, None
    a0, b0 = a.mean(), b.mean()
    a, b = a - a0, b - b0
    zc = float(np.partition(z, n // 2)[n // 2])  # the median depth (upper middle)
    sigma = 1.5e-3 * zc * zc  # Kinect v1 depth noise at the trunk's depth (TrunkConfig)
    thr = cfg.front_min_m + cfg.front_noise_sigmas * sigma
    # the refits' one-sided trim: the trunk's own scatter, not the arm threshold
    trim = min(thr, cfg.front_fit_trim_m + sigma) if cfg.front_fit_trim_m > 0 else thr
    step = -(-n // max(1, cfg.front_fit_max_samples))  # a lattice subsample: plenty for six coefficients
    sa, sb, sz = a[::step], b[::step], z[::step]
    # the design matrix [1, a, b, a^2, b^2, a b], its columns written in place
    As = np.empty((len(sz), 6))
    As[:, 0] = 1.0
    As[:, 1] = sa
    As[:, 2] = sb
    np.multiply(sa, sa, out=As[:, 3])
    np.multiply(sb, sb, out=As[:, 4])
    np.multiply(sa, sb, out=As[:, 5])
    keep = None  # (the first fit: every sample, no copy)
    coef = None
    for _ in range(cfg.front_fit_iterations):
        if (len(sz) if keep is None else np.count_nonzero(keep)) < 30:
            return none, None
        if keep is None:
            M, y = As, sz
        else:
            M, y = As.compress(keep, axis=0), sz.compress(keep)  # (~4x cheaper than As[keep])
        # the 6x6 normal equations (centred coordinates keep them well conditioned), by cv2's LU
        # (numpy's solve costs ~4x as much in call overhead on a 6x6 system)
        ok, sol = cv2.solve(M.T @ M, (y @ M).reshape(6, 1), flags=cv2.DECOMP_LU)
        coef = sol.ravel() if ok else np.linalg.lstsq(M, y, rcond=None)[0]
        r = sz - As @ coef
        new_keep = r >= -trim
        if cfg.front_fit_trim_behind:
            new_keep &= r <= thr  # (not the front surface either: behind it, TrunkConfig)
        if new_keep.all() if keep is None else np.array_equal(new_keep, keep):
            break
        keep = new_keep
    if coef is None:
        return none, None
    # resid = z - (c0 + c1 a + c2 b + c3 a a + c4 b b + c5 a b): that sum, in that order, in place
    s = coef[1] * a
    s += coef[0]
    t = coef[2] * b
    s += t
    np.multiply(coef[3], a, out=t)
    t *= a
    s += t
    np.multiply(coef[4], b, out=t)
    t *= b
    s += t
    np.multiply(coef[5], a, out=t)
    t *= b
    s += t
    np.subtract(z, s, out=s)
    g = cfg.front_grow_m if grow_m is None else grow_m
    grow = g + sigma if g > 0 else None
    return s < -thr, (s < -min(thr, grow) if grow is not None else None)


def _grown_front(front: np.ndarray, near: np.ndarray, at: np.ndarray, shape: tuple[int, int],
                 seed_px: int, reach_px: int) -> np.ndarray:
    """front plus the ``near`` points within reach_px of a front point, 8-connected through such
    points to a limb-wide front patch.

    front, near: (N,) bool over the crop's flat indices ``at`` (near includes front). The
    growth starts only where the front points hold a seed_px x seed_px square (an arm is at
    least that broad): a forearm's 1-3 px edge of mixed readings or noise specks start none."""
    if np.count_nonzero(near) == np.count_nonzero(front):
        return front
    f = np.zeros(shape[0] * shape[1], np.uint8)
    f[at[front]] = 1
    f = f.reshape(shape)
    k = max(1, int(seed_px))
    core = cv2.erode(f, np.ones((k, k), np.uint8)) if k > 1 else f
    if not core.any():
        return front
    m = np.zeros(shape[0] * shape[1], np.uint8)
    m[at[near]] = 1
    # only within reach_px of the front points: the growth bridges a cut through the arm, it
    # does not spread over the chest's own forward-bulging parts
    r = 2 * max(1, int(reach_px)) + 1
    m = m.reshape(shape) & cv2.dilate(f, np.ones((r, r), np.uint8))
    n, comp = cv2.connectedComponents(m, connectivity=8)
    seeded = np.zeros(n, bool)
    seeded[comp[core > 0]] = True
    seeded[0] = False
    return front | seeded.take(comp.ravel().take(at))


def _corridor_grown(front: np.ndarray, near: np.ndarray, at: np.ndarray, la: np.ndarray, hb: np.ndarray,
                    w: int, seed_px: int, corridors) -> np.ndarray:
    """front plus the ``near`` points inside an upper arm's corridor 8-connected through such
    points to a limb-wide front patch (seed_px across: noise specks and 1-3 px rims start none).

    front, near: (N,) bool over the crop's flat indices ``at`` (crop width w), la/hb their lateral
    and height; corridors: a callable giving [(p, q, r)] (_in_corridors), asked only when a patch
    exists and there are points to grow into. Worked on the box of those points only."""
    k = max(1, int(seed_px))
    fi = np.flatnonzero(front)
    cand = np.flatnonzero(near & ~front)
    if not cand.size or fi.size < k * k:
        return front
    fr, fc = np.divmod(at.take(fi), w)
    r0, c0 = int(fr.min()), int(fc.min())
    f = np.zeros((int(fr.max()) + 1 - r0, int(fc.max()) + 1 - c0), np.uint8)
    f[fr - r0, fc - c0] = 1
    core = cv2.erode(f, np.ones((k, k), np.uint8)) if k > 1 else f
    if not core.any():
        return front
    # (only the points in front by more than the scatter and not past the threshold are tested
    # against the corridors: a few hundred, not the trunk's thousands)
    segs = corridors()
    if not segs:
        return front
    cand = cand[_in_corridors(la.take(cand), hb.take(cand), segs)]
    if not cand.size:
        return front
    cr, cc = np.divmod(at.take(cand), w)
    R0, C0 = min(r0, int(cr.min())), min(c0, int(cc.min()))
    R1, C1 = max(r0 + f.shape[0], int(cr.max()) + 1), max(c0 + f.shape[1], int(cc.max()) + 1)
    m = np.zeros((R1 - R0, C1 - C0), np.uint8)
    m[fr - R0, fc - C0] = 1
    m[cr - R0, cc - C0] = 1
    n, comp = cv2.connectedComponents(m, connectivity=8)
    seeded = np.zeros(n, bool)
    seeded[comp[r0 - R0:r0 - R0 + f.shape[0], c0 - C0:c0 - C0 + f.shape[1]][core > 0]] = True
    seeded[0] = False
    out = front.copy()
    out[cand[seeded.take(comp[cr - R0, cc - C0])]] = True
    return out


def _arm_ends(sel: np.ndarray, hts: np.ndarray, latc: np.ndarray) -> list[tuple[float, float]]:
    """(lateral, height) of a lower arm's two ends along its major axis (means of the extreme 5 %
    of its pixels with a height; ``sel`` its mask); [] when it has too few."""
    x, y, w, h = cv2.boundingRect(as_u8(sel))  # (its box only: the same pixels, in the same order)
    if w * h < 20:
        return []
    ys, xs = np.nonzero(sel[y:y + h, x:x + w])
    at = (ys + y) * sel.shape[1] + (xs + x)  # (flat crop indices: one gather per grid)
    b = hts.ravel().take(at)
    ok = np.isfinite(b)
    if np.count_nonzero(ok) < 20:
        return []
    a, b = latc.ravel().take(at.compress(ok)).astype(np.float64), b.compress(ok).astype(np.float64)
    n = len(a)
    da, db = a - a.sum() / n, b - b.sum() / n
    theta = 0.5 * np.arctan2(2 * float(da @ db), float(da @ da) - float(db @ db))
    t = da * np.cos(theta) + db * np.sin(theta)
    k = max(1, n // 20)
    lo, hi = np.argpartition(t, k - 1)[:k], np.argpartition(t, n - k)[n - k:]
    return [(float(a.take(lo).sum()) / k, float(b.take(lo).sum()) / k),
            (float(a.take(hi).sum()) / k, float(b.take(hi).sum()) / k)]


def _in_corridors(a: np.ndarray, b: np.ndarray, segs: list) -> np.ndarray:
    """Which points (a lateral, b height) lie within r of any segment p -> q of the corridors
    [(p, q, r)] (all segments at once: one (segments, points) array)."""
    P = np.array([s[0] for s in segs], np.float64)
    D = np.array([s[1] for s in segs], np.float64) - P
    r2 = np.array([s[2] * s[2] for s in segs], np.float64)[:, None]
    L2 = np.maximum((D * D).sum(axis=1), 1e-12)[:, None]
    pa, pb = a[None, :] - P[:, :1], b[None, :] - P[:, 1:]
    da, db = D[:, :1], D[:, 1:]
    u = (pa * da + pb * db) / L2
    np.minimum(np.maximum(u, 0.0, out=u), 1.0, out=u)
    ea, eb = pa - u * da, pb - u * db
    return (ea * ea + eb * eb <= r2).any(axis=0)


def _not_in_front(idx: np.ndarray, hts_f: np.ndarray, lat_f: np.ndarray, depth_f: np.ndarray, cfg,
                  shape: tuple[int, int] | None = None, seed_px: int = 1,
                  corridors=None) -> np.ndarray:
    """The flat crop indices ``idx`` (a trunk, ascending) without its points in front of its surface.

    shape: the crop's (h, w); with it (and TrunkConfig.front_grow_m on), a point in front by
    more than the trunk's own scatter that joins a limb-wide patch (seed_px across) of points
    past the arm threshold through such points goes too (the rest of that arm's surface).
    corridors: a callable giving [(shoulder, arm end, r)], the (lateral, height) segments of the
    upper arms (_arm_corridors; with shape; asked only when there is a limb-wide front patch and
    points to grow into): within one, a point in front by more than
    TrunkConfig.arm_corridor_grow_m + sigma(z) joined through such points to a limb-wide front
    patch goes too."""
    z = depth_f[idx].astype(np.float64)
    ok = z > 0
    n_ok = int(np.count_nonzero(ok))
    if n_ok < 60:
        return idx
    at = idx if n_ok == len(idx) else idx[ok]
    la, hb = lat_f[at].astype(np.float64), hts_f[at].astype(np.float64)
    use_corr = corridors is not None and shape is not None
    if use_corr:
        front, near_c = _front_points(z if n_ok == len(idx) else z[ok], la, hb, cfg, grow_m=cfg.arm_corridor_grow_m)
        near = None
        if cfg.front_grow_m > 0:  # (the general growth's own margin)
            front, near = _front_points(z if n_ok == len(idx) else z[ok], la, hb, cfg)
    else:
        front, near = _front_points(z if n_ok == len(idx) else z[ok], la, hb, cfg)
    if not front.any():
        return idx
    if use_corr and near_c is not None:
        base = front
        front = _corridor_grown(base, near_c, at, la, hb, shape[1], seed_px, corridors)
        if near is not None:
            front |= _grown_front(base, near, at, shape, seed_px, 2 * seed_px)
    elif near is not None and shape is not None:
        front = _grown_front(front, near, at, shape, seed_px, 2 * seed_px)
    if n_ok == len(idx):
        return idx[~front]
    drop = np.zeros(len(idx), bool)
    drop[np.flatnonzero(ok)[front]] = True
    return idx[~drop]


def _in_front_of_surface(trunk: np.ndarray, hts: np.ndarray, latc: np.ndarray, depth: np.ndarray,
                         cfg, seed_px: int | None = None) -> np.ndarray:
    """(crop) mask of the pixels of `trunk` in front of the trunk's own front surface (_front_points);
    with seed_px, grown as segment_trunks grows it (_grown_front)."""
    idx = np.flatnonzero(trunk)
    kept = _not_in_front(idx, np.ascontiguousarray(hts).ravel(), np.ascontiguousarray(latc).ravel(),
                         np.ascontiguousarray(depth).ravel(), cfg,
                         trunk.shape if seed_px is not None else None, seed_px or 1)
    out = np.zeros(trunk.size, bool)
    out[idx] = True
    out[kept] = False
    return out.reshape(trunk.shape)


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


def _arm_corridors(la_l: np.ndarray, la_r: np.ndarray, hts: np.ndarray, latc: np.ndarray, mid: float,
                   shoulder_m: float, stature: float, cfg) -> list:
    """The upper arms' corridors [(shoulder, arm end, half width)] in (lateral, height), one per
    lower-arm end within a stretched upper arm's length of the shoulder on its side of the
    midline (TrunkConfig.arm_corridor_*); [] when off."""
    r = cfg.arm_corridor_half_width_ratio * stature
    if r <= 0:
        return []
    half_sh = 0.5 * anth.SHOULDER_BREADTH_RATIO * stature
    reach = cfg.arm_corridor_max_length_ratio * stature
    out = []
    # Either end of either lower arm may be where an upper arm ends: the elbow end (the elbow is
    # the end nearer its own shoulder unless the hand is raised) or, with the forearms crossed or
    # a hand at the other elbow, the other arm's hand lying at that elbow -- and separation's
    # left/right can be swapped there (arm_sides.py settles them after this step). So each end
    # within a stretched upper arm's length of the shoulder on its side of the midline ends a
    # corridor.
    for mask in (la_l, la_r):
        for e in _arm_ends(mask, hts, latc):
            if e[0] == mid:
                continue
            sign = 1.0 if e[0] > mid else -1.0  # (the person's left is +lateral)
            s = (mid + sign * half_sh, shoulder_m)
            if (e[0] - s[0]) ** 2 + (e[1] - s[1]) ** 2 > reach * reach:
                continue
            out.append((s, e, r))
    return out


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
        upper = idx_u[np.abs(lat_f[idx_u] - midline) <= half_u]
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
