"""Trunk points in front of the trunk's own front surface (arms across the chest) and the upper arms' corridors (paper II-D-2, step 6)."""

from __future__ import annotations

import cv2
import numpy as np

from woz_console.perception import anthropometry as anth
from woz_console.perception.mask_views import as_u8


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
