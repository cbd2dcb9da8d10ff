"""Upper-trunk candidates that are an arm lying over or beside the chest: beyond its outline's depth step, or the inner strip of an upper arm adjoining the chest band (paper II-D-2, step 6)."""

from __future__ import annotations

import cv2
import numpy as np

from woz_console.perception.foreground_config import ForegroundConfig
from woz_console.perception.kinect_noise import kinect_disparity_step_m

def step_threshold_m(depth_m: float, min_m: float, levels: float, foreground: ForegroundConfig) -> float:
    """The least depth step (m) taken for an occluding edge at ``depth_m``: min_m plus
    ``levels`` Kinect v1 disparity steps (kinect_noise.kinect_disparity_step_m, z^2 / (8 f b):
    0.8 cm at 1.7 m, 2.6 cm at 3 m; a smooth surface never jumps that much between two pixels)."""
    return min_m + levels * float(kinect_disparity_step_m(float(depth_m), foreground))


def _runs(pos: np.ndarray, near: np.ndarray, ww: int, outward: int) -> np.ndarray:
    """Flat grid indices of the runs that start at each step nearer and end before the next
    event met going outward along its row (or at the row's end).

    pos: one side's events' flat (row * ww + column) grid indices, in outward order (ascending
    for outward +1, columns increasing; descending for -1); near: which are steps nearer (the
    others are steps back)."""
    i = np.flatnonzero(near)
    if not i.size:
        return i
    row = pos // ww
    has_next = i + 1 < len(pos)
    j = np.where(has_next, i + 1, i)
    has_next &= row.take(j) == row.take(i)
    if outward > 0:
        start = pos.take(i)
        end = np.where(has_next, pos.take(j), (row.take(i) + 1) * ww)  # (exclusive)
    else:
        end = pos.take(i) + 1
        start = np.where(has_next, pos.take(j) + 1, row.take(i) * ww)
    n = end - start
    # every index of every run: the starts repeated, plus 0, 1, ... within each run
    offs = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    return np.repeat(start, n) + offs


def behind_occluding_edge(idx: np.ndarray, width: int, depth_f: np.ndarray, side: np.ndarray,
                          threshold_m: float, gap_px: int, open_px: int) -> np.ndarray:
    """Which of the trunk pixels ``idx`` lie beyond a NEARER depth step met going outward from
    the midline along their row, and before a step back (the outline of an arm in front).

    idx: (N,) flat crop indices (crop width ``width``) of the upper trunk's candidates, all with
    a reading; depth_f the crop's flat depth; side: (N,) bool, True on the +lateral (image +x)
    side of the midline. A step is a depth change of more than threshold_m between pixels
    gap_px apart on the same side (gap_px 2: the one mixed pixel at an edge is stepped over).
    Going outward from the trunk's midline a convex chest only recedes or, turned, approaches
    smoothly; what starts with a jump towards the camera is in front of it until a jump back.
    The marked pixels are then opened by an open_px square (a limb is at least that broad:
    a noise spike or a 1-2 px rim marks nothing). Returns (N,) bool."""
    n = len(idx)
    out = np.zeros(n, bool)
    g = int(gap_px)
    ww = int(width)
    if n < 60 or g < 1 or ww <= g:
        return out
    # the candidates' rows (idx ascending) at the crop's whole width: their depth (NaN
    # elsewhere: the background and the other parts make no steps) and side
    r0 = int(idx[0]) // ww
    base = r0 * ww
    size = (int(idx[-1]) // ww + 1) * ww - base
    at = idx - base
    zc = np.full(size, np.nan, np.float32)
    zc[at] = depth_f.take(idx)
    sg = np.zeros(size, np.int8)  # 0 no candidate, 1 -x side, 2 +x side
    sg[at] = side.view(np.int8) + np.int8(1)
    d = zc[g:] - zc[:-g]  # pairs (i, i + g): g columns apart on one row unless they wrap
    e = np.flatnonzero(np.abs(d) > threshold_m)  # (the steps are few: sparse from here)
    if not e.size:
        return out
    si = sg.take(e)
    e_ok = (sg.take(e + g) == si) & (e % ww < ww - g)
    e, si = e[e_ok], si[e_ok]
    if not e.size:
        return out
    nearer_px = d.take(e) < 0  # nearer going +x
    painted = []
    plus = si == 2
    if plus.any():  # +x side: the event at the outer pixel, i + g; going +x
        pp = _runs(e[plus] + g, nearer_px[plus], ww, 1)
        painted.append(pp[sg.take(pp) == 2])  # (a run covers only its side's candidates)
    minus = ~plus
    if minus.any():  # -x side: the event at the outer pixel, i; going -x (nearer: not nearer going +x)
        pm = _runs(e[minus][::-1], ~nearer_px[minus][::-1], ww, -1)
        painted.append(pm[sg.take(pm) == 1])
    p = np.concatenate(painted) if len(painted) > 1 else painted[0]
    if not p.size:
        return out
    # opened on the painted pixels' box only (plus the kernel's reach)
    k = int(open_px) | 1  # (odd: an even opening's one anchor shifts the result a pixel)
    pr, pc = np.divmod(p, ww)
    y0, x0 = max(0, int(pr.min()) - k), max(0, int(pc.min()) - k)
    y1, x1 = int(pr.max()) + 1 + k, min(ww, int(pc.max()) + 1 + k)
    arm = np.zeros((y1 - y0, x1 - x0), np.uint8)
    arm[pr - y0, pc - x0] = 1
    if k > 1:
        # (outside the box is no arm: cv2's default border would let a strip at its edge stay)
        arm = cv2.morphologyEx(arm, cv2.MORPH_OPEN, np.ones((k, k), np.uint8),
                               borderType=cv2.BORDER_CONSTANT, borderValue=0)
    qr, qc = np.nonzero(arm)  # (painted pixels only: all candidates)
    if qr.size:
        out[np.searchsorted(idx, (qr + y0) * ww + (qc + x0) + base)] = True
    return out


def arm_strip(upper: np.ndarray, outside: np.ndarray, width: int, depth_f: np.ndarray, breadth_px: float,
              min_out_px: int, behind_m: float, holes: np.ndarray | None = None,
              min_take_px: int = 1) -> np.ndarray:
    """Which of the upper trunk's candidates ``upper`` are the inner strip of an upper arm that
    adjoins the chest band from outside along their row, short of its breadth.

    upper: (N,) ascending flat crop indices (crop width ``width``) of the chest band's candidates
    (within the trunk's half-width of its midline); outside: flat indices of the band's other
    body pixels (beyond the half-width); holes: (h, w) bool, the crop's foreground pixels
    without a reading (a run crosses the sensor's holes in the arm), or None. Per row and
    side, the run of outside pixels that starts next to the band's outermost candidate is an
    arm's visible part when it is at least min_out_px long (a 1-3 px flank beyond a half-width
    cut is no arm); an upper arm is breadth_px across, so the band's candidates within
    breadth_px of the run's outer end are the arm's too -- unless the run lies more than
    behind_m behind them on average (an arm hidden behind the back or the far flank shows a
    sliver: the chest beside it is chest). A run a full breadth long takes nothing (an arm
    hanging beside the chest). Returns (N,) bool."""
    n = len(upper)
    ww = int(width)
    b = int(round(breadth_px))
    none = np.zeros(n, bool)
    if n < 60 or not len(outside) or b <= min_out_px:
        return none
    r0 = int(upper[0]) // ww
    r1 = int(upper[-1]) // ww + 1
    nr, base = r1 - r0, r0 * ww
    at = upper - base
    row = at // ww
    col = at - row * ww
    ox = np.asarray(outside)
    ox = ox[(ox >= base) & (ox < r1 * ww)] - base
    oz_f = np.zeros(nr * ww, bool)
    oz_f[ox] = True
    OZ = oz_f.reshape(nr, ww)  # outside, with a reading
    O = OZ | holes[r0:r1] if holes is not None else OZ
    # each row's outermost candidates (upper is in image order)
    new = np.flatnonzero(row[1:] != row[:-1]) + 1
    first = np.concatenate(([0], new))
    last = np.concatenate((new - 1, [n - 1]))
    rows = row.take(first)
    k = np.arange(b)
    sides = []
    for side, edge in ((1, col.take(last)), (-1, col.take(first))):
        oc = edge[:, None] + side * (1 + k)  # the b columns beyond the edge, outward
        ov = (oc >= 0) & (oc < ww)
        occ = np.clip(oc, 0, ww - 1)
        run = O[rows[:, None], occ] & ov
        n_out = np.where(run.all(1), b, np.argmin(run, 1))  # (the run's length, up to b)
        cand = (n_out >= min_out_px) & (n_out <= b - max(1, int(min_take_px)))
        if cand.any():
            sides.append((side, edge, occ, ov, n_out, cand))
    if not sides:  # (the common case: no arm, or arms wholly beside the chest)
        return none
    Z = depth_f[base:r1 * ww].reshape(nr, ww)
    c_f = np.zeros(nr * ww, bool)
    c_f[at] = True
    C = c_f.reshape(nr, ww)
    take_from = np.full(nr, ww)  # per row: candidates at columns >= take_from are the arm's (+x side)
    take_to = np.full(nr, -1)  # ... and at columns < take_to (-x side)
    for side, edge, occ, ov, n_out, cand in sides:
        i = np.flatnonzero(cand)
        rr, e, no = rows.take(i), edge.take(i), n_out.take(i)
        occ, ov = occ[i], ov[i]
        m = b - no  # the arm's breadth not seen outside: taken from the band
        oz = OZ[rr[:, None], occ] & ov & (k[None, :] < no[:, None])
        z_out = np.where(oz, Z[rr[:, None], occ], 0.0).sum(1, dtype=np.float64) / np.maximum(oz.sum(1), 1)
        cc = e[:, None] - side * k  # the b columns from the edge inward
        cv = (cc >= 0) & (cc < ww) & (k[None, :] < m[:, None])
        ccc = np.clip(cc, 0, ww - 1)
        cw = C[rr[:, None], ccc] & cv
        nc = cw.sum(1)
        # (the mean over the m columns' readings, per candidate there)
        sel = cw | (OZ[rr[:, None], ccc] & cv)
        z_c = np.where(sel, Z[rr[:, None], ccc], 0.0).sum(1, dtype=np.float64) / np.maximum(nc, 1)
        ok = (nc > 0) & (z_out <= z_c + behind_m)
        if side > 0:
            take_from[rr[ok]] = (e - m + 1)[ok]
        else:
            take_to[rr[ok]] = (e + m)[ok]
    return (col >= take_from.take(row)) | (col < take_to.take(row))
