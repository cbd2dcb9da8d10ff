"""Paper II-D-1, Case 3a and forearm strips: a region split along its fitted ellipse's major axis, or into two straight forearm strips."""

from __future__ import annotations

import math

import cv2
import numpy as np

from woz_console.perception.delaunay_split import RectCache, _rect
from woz_console.perception.partial_sort import np_percentile
from woz_console.perception.segmentation_config import SeparationConfig


def _nonzero(mask: np.ndarray, rects: RectCache | None = None) -> tuple[np.ndarray, np.ndarray]:
    """np.nonzero of a full-frame mask, searching only its bounding box."""
    x, y, w, h = _rect(mask, rects)
    ys, xs = np.nonzero(mask[y:y + h, x:x + w])
    return ys + y, xs + x


def split_major_axis(mask: np.ndarray, rects: RectCache | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Case 3(a): cut a region along the major axis of its moment ellipse (through the centroid)."""
    ys, xs = _nonzero(mask, rects)
    cx, cy = xs.mean(), ys.mean()
    dx, dy = xs - cx, ys - cy
    mu20, mu02, mu11 = (dx * dx).mean(), (dy * dy).mean(), (dx * dy).mean()
    theta = 0.5 * math.atan2(2 * mu11, mu20 - mu02)  # major-axis direction
    nx, ny = -math.sin(theta), math.cos(theta)  # its normal
    side = dx * nx + dy * ny >= 0
    return _pixels_mask(mask, ys, xs, side, rects), _pixels_mask(mask, ys, xs, ~side, rects)


def _pixels_mask(like: np.ndarray, ys: np.ndarray, xs: np.ndarray, sel: np.ndarray,
                 rects: RectCache | None = None) -> np.ndarray:
    """A bool mask shaped like `like` of the pixels (ys, xs)[sel] (its bounding box remembered)."""
    out = np.zeros_like(like, dtype=bool)
    py, px = ys[sel], xs[sel]
    out[py, px] = True
    if py.size and rects is not None:
        x0, y0 = int(px.min()), int(py.min())
        rects.remember(out, (x0, y0, int(px.max()) - x0 + 1, int(py.max()) - y0 + 1))
    return out


def _strip_fit(xs: np.ndarray, ys: np.ndarray, half_width_px: float,
               angles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The straight strip (2 x half_width_px wide) holding most of the points: a Hough transform
    with the strip's width as the accumulator bin, deterministic. Returns (centre point, unit
    direction, inlier mask), the line refined by PCA on the strip's points."""
    nx, ny = -np.sin(angles), np.cos(angles)  # normals of lines at each angle
    # (angles, points) distances along each normal, then their bins; in place (the same float64
    # products, sums and truncation as the plain expressions, without four temporaries).
    d = np.multiply.outer(nx, xs)
    d += np.multiply.outer(ny, ys)
    lo = np.floor(d.min()).astype(int)
    d -= lo
    w = max(1, int(round(2 * half_width_px)))
    # Bins by truncation, as astype(int) does, in 16 bits (d spans the region: < 65536 px), and
    # their counts by cv2.calcHist on the integer bin numbers (exact: unit-width bins from 0;
    # ~4x np.bincount's time) while all (angle, bin) cells fit in 16 bits.
    # (every projection of the centred points lies within +-r of 0, so d - lo <= 2 r + 1)
    r = math.hypot(float(np.abs(xs).max()), float(np.abs(ys).max())) if xs.size else 0.0
    bins = d.astype(np.uint16) if 2.0 * r + 2.0 < 65535.0 else d.astype(np.int64)
    n_bins = int(bins.max()) + 1
    n_cells = len(angles) * (n_bins + w)
    flat = bins + (np.arange(len(angles), dtype=bins.dtype) * (n_bins + w))[:, None] \
        if n_cells <= 65535 else bins.astype(np.int64) + (np.arange(len(angles)) * (n_bins + w))[:, None]
    if flat.dtype == np.uint16:
        hist = cv2.calcHist([flat.reshape(1, -1)], [0], None, [n_cells], [0, n_cells]).astype(np.int64)
    else:
        hist = np.bincount(flat.ravel(), minlength=n_cells)
    hist = hist.reshape(len(angles), n_bins + w)
    csum = np.cumsum(hist, axis=1)
    win = csum[:, w:] - csum[:, :-w]  # points in [b + 1, b + w]
    k, b = np.unravel_index(int(np.argmax(win)), win.shape)
    inl = (bins[k] > b) & (bins[k] <= b + w)
    c, u = _pca_line(xs[inl], ys[inl])
    # Re-select the strip about the refined line (the Hough angle step is coarse).
    dist = np.abs((xs - c[0]) * -u[1] + (ys - c[1]) * u[0])
    return c, u, dist <= half_width_px


def _pca_line(xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centre and unit major-axis direction of a point set."""
    cx, cy = xs.mean(), ys.mean()
    dx, dy = xs - cx, ys - cy
    # The 2x2 covariance's major eigenvector in closed form (np.cov + eigh cost ~5x as much);
    # its sign is arbitrary, as eigh's is: every use is a distance to the line or a position
    # along it measured with this same direction.
    theta = 0.5 * math.atan2(2.0 * float(dx @ dy), float(dx @ dx) - float(dy @ dy))
    return np.array([cx, cy]), np.array([math.cos(theta), math.sin(theta)])


def _line_distance(xs: np.ndarray, ys: np.ndarray, c: np.ndarray, u: np.ndarray) -> np.ndarray:
    return np.abs((xs - c[0]) * -u[1] + (ys - c[1]) * u[0])


def _two_lines(xs: np.ndarray, ys: np.ndarray, lines: list, iterations: int):
    """Two-line k-means from a start: each pixel to the nearer line, each line refitted (PCA) to
    its pixels. Returns (lines, pixels of line one, mean squared distance to the nearer line)."""
    n = xs.size
    one = _line_distance(xs, ys, *lines[0]) <= _line_distance(xs, ys, *lines[1])
    n_one = np.count_nonzero(one)
    for _ in range(iterations):
        if min(n_one, n - n_one) < 10:
            break
        other = ~one
        lines = [_pca_line(xs[one], ys[one]), _pca_line(xs[other], ys[other])]
        new = _line_distance(xs, ys, *lines[0]) <= _line_distance(xs, ys, *lines[1])
        if np.array_equal(new, one):
            break
        one = new
        n_one = np.count_nonzero(one)
    if min(n_one, n - n_one) < 10:
        return lines, one, float("inf")
    d = np.minimum(_line_distance(xs, ys, *lines[0]), _line_distance(xs, ys, *lines[1]))
    return lines, one, float((d * d).mean())


def _segment_distance(xs: np.ndarray, ys: np.ndarray, c: np.ndarray, u: np.ndarray,
                      t0: float, t1: float) -> np.ndarray:
    """Distance of each point to the segment c + t u, t in [t0, t1]."""
    t = np.clip((xs - c[0]) * u[0] + (ys - c[1]) * u[1], t0, t1)
    return np.hypot(xs - (c[0] + t * u[0]), ys - (c[1] + t * u[1]))


def _segments(sx: np.ndarray, sy: np.ndarray, lines: list, one: np.ndarray, hw: float,
              config: SeparationConfig) -> list[tuple[np.ndarray, np.ndarray, float, float]]:
    """Each forearm's axis segment (centre, direction, t0, t1): its extent along its line
    between the 1st and 99th percentiles of its points."""
    segs = []
    sels = (one, ~one)
    if config.crossed_extent_margin > 0:
        # (each forearm's extent from the points clearly nearer its axis than the other's, by
        # crossed_extent_margin half-breadths: where near-parallel axes lie less than a forearm
        # apart, the one forearm's end beyond the other's is split between them by distance)
        d0, d1 = _line_distance(sx, sy, *lines[0]), _line_distance(sx, sy, *lines[1])
        m = config.crossed_extent_margin * hw
        clear = (d0 + m <= d1, d1 + m <= d0)
        if min(np.count_nonzero(clear[0]), np.count_nonzero(clear[1])) >= 10:
            sels = clear
    for (c, u), sel in zip(lines, sels):
        t = (sx[sel] - c[0]) * u[0] + (sy[sel] - c[1]) * u[1]
        segs.append((c, u, float(np_percentile(t, 1)), float(np_percentile(t, 99))))
    return segs


def _nearer_first(xs: np.ndarray, ys: np.ndarray, segs: list) -> np.ndarray:
    """The points nearer the first forearm's axis segment than the second's."""
    return _segment_distance(xs, ys, *segs[0]) <= _segment_distance(xs, ys, *segs[1])


class _EndShares:
    """A region's two ends along its major axis (the outer end_fraction of its points each):
    how far apart two forearms hold them, and the two lines through its end thirds."""

    def __init__(self, xs: np.ndarray, ys: np.ndarray, theta: float, end_fraction: float) -> None:
        self.xs, self.ys = xs, ys
        self.t = xs * math.cos(theta) + ys * math.sin(theta)
        self.lo = self.t <= np_percentile(self.t, 100 * end_fraction)
        self.hi = self.t >= np_percentile(self.t, 100 * (1 - end_fraction))

    def apart(self, first: np.ndarray) -> float:
        """|share of one end - share of the other| the first forearm holds (first: bool per
        point): 1 = each forearm holds one end whole, 0 = both hold as much of each."""
        return abs(float(first[self.lo].mean()) - float(first[self.hi].mean()))

    def start_lines(self) -> list:
        lo = self.t <= np_percentile(self.t, 100.0 / 3.0)
        hi = self.t >= np_percentile(self.t, 200.0 / 3.0)
        return [_pca_line(self.xs[lo], self.ys[lo]), _pca_line(self.xs[hi], self.ys[hi])]


def split_crossed(mask: np.ndarray, px_per_m: float, *, config: SeparationConfig,
                  rects: RectCache | None = None,
                  fit_max_points: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Case 3(a), refined: the two forearms as the two straight strips that cover the region.

    The paper cuts along the ellipse's major axis, which is right when the forearms lie
    stacked in parallel but cuts both in two when they cross at an angle (the elbows at the
    region's two ends, each hand tucked at the other side). Ours: forearm one = the straight
    strip of a forearm's width holding most of the region (a Hough transform on the region's
    pixels, strip width from anthropometry projected at the depth), forearm two = the same on
    the rest. From that start and from the paper's major-axis halves, a two-line k-means
    settles on two forearm axes; the start whose lines fit the region better (mean squared
    distance) wins, so forearms stacked in parallel still split as the paper does. Every
    pixel then goes to the nearer forearm's axis segment. When the rest after the first strip
    is too small to be a forearm the major-axis split is kept. Each crossed forearm holds one
    end of the region: a fit (or major-axis split) whose two forearms do not hold the ends
    apart gives way to one that does, from a third start through the region's end thirds
    (SeparationConfig.crossed_end_exclusive_min).

    fit_max_points: the two forearm axes are found on a regular subsample of at most this many
    pixels (None = all); every pixel is then assigned to the nearer one.
    """
    ys, xs = _nonzero(mask, rects)
    hw = max(1.5, config.crossed_strip_half_width_m * px_per_m)
    if xs.size < 20:
        return split_major_axis(mask, rects)
    ox, oy = xs.mean(), ys.mean()
    fx, fy = (xs - ox).astype(np.float64), (ys - oy).astype(np.float64)
    angles = np.deg2rad(np.arange(0.0, 180.0, config.crossed_angle_step_deg))
    # (the lines found on a regular subsample when asked: the pixels come in raster order)
    step = 1 if fit_max_points is None else max(1, -(-xs.size // fit_max_points))
    sx, sy = (fx, fy) if step == 1 else (fx[::step], fy[::step])
    c1, u1, in1 = _strip_fit(sx, sy, hw, angles)
    rest = ~in1
    theta = 0.5 * math.atan2(2 * (sx * sy).mean(), (sx * sx).mean() - (sy * sy).mean())
    excl_min = config.crossed_end_exclusive_min
    ends = _EndShares(sx, sy, theta, config.crossed_end_fraction) if excl_min > 0 else None
    if rest.sum() < config.crossed_min_rest_fraction * sx.size:
        halves = split_major_axis(mask, rects)
        if ends is None:
            return halves
        # (the paper's cut too must leave each forearm one end; else the end-thirds fit, when
        # that does: SeparationConfig.crossed_end_exclusive_min)
        first = halves[0][ys, xs]
        if ends.apart(first if step == 1 else first[::step]) >= excl_min:
            return halves
        fit = _two_lines(sx, sy, ends.start_lines(), config.crossed_refine_iterations)
        segs = _segments(sx, sy, fit[0], fit[1], hw, config)
        if fit[2] == float("inf") or ends.apart(_nearer_first(sx, sy, segs)) < excl_min:
            return halves
        one = _nearer_first(fx, fy, segs)
        return _pixels_mask(mask, ys, xs, one, rects), _pixels_mask(mask, ys, xs, ~one, rects)
    c2, u2, _ = _strip_fit(sx[rest], sy[rest], hw, angles)
    # Second start: the paper's major-axis halves (right for forearms stacked in parallel,
    # where a strip of a forearm's width can also lie diagonally across both).
    half = sx * -math.sin(theta) + sy * math.cos(theta) >= 0
    starts = [[(c1, u1), (c2, u2)]]
    if min(half.sum(), (~half).sum()) >= 10:
        starts.append([_pca_line(sx[half], sy[half]), _pca_line(sx[~half], sy[~half])])
    if ends is not None:
        # Third start: the lines through the region's two end thirds along its major axis,
        # each forearm's hand end (SeparationConfig.crossed_end_exclusive_min).
        starts.append(ends.start_lines())
    fits = [_two_lines(sx, sy, lines, config.crossed_refine_iterations) for lines in starts]
    best = 0
    for k in range(1, len(fits)):
        if fits[k][2] < fits[best][2] - 1e-9:
            best = k
    segs = _segments(sx, sy, fits[best][0], fits[best][1], hw, config)
    if ends is not None and ends.apart(_nearer_first(sx, sy, segs)) < excl_min:
        # Each forearm holds one of the region's two ends (each hand reaches farther out than
        # the other forearm's elbow): a fit whose two forearms hold about as much of each end
        # is the two parallel diagonals of forearms stacked across the body; the best fit that
        # holds them apart is taken instead.
        held = []
        for k, (lines, one, resid) in enumerate(fits):
            if k != best and resid < float("inf"):
                sg = _segments(sx, sy, lines, one, hw, config)
                if ends.apart(_nearer_first(sx, sy, sg)) >= excl_min:
                    held.append((resid, k, sg))
        if held:
            _, best, segs = min(held, key=lambda h: (h[0], h[1]))
    # Final assignment by distance to each forearm's segment (its extent along its axis), so
    # a pixel beyond one forearm's end on its extended line goes to the other.
    one = _nearer_first(fx, fy, segs)
    return _pixels_mask(mask, ys, xs, one, rects), _pixels_mask(mask, ys, xs, ~one, rects)


def split_by_depth(mask: np.ndarray, depth_image_m: np.ndarray, px_per_m: float, *,
                   config: SeparationConfig, edge_threshold_m: float, min_piece_px: float,
                   rects: RectCache | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """Two forearms of one skin region as the one in front and the one behind it (ours).

    Where one forearm lies across the other (arms crossed, a hand grasping the other elbow)
    the front one occludes the other along its whole outline: a depth step of about a
    forearm's thickness (LOWER_ARM_SKIN_BREADTH_M, 0.045-0.10 m) against neighbours on one
    surface that differ by at most edge_threshold_m (the Kinect v1 surface-continuity rule of
    the foreground, kinect_noise.kinect_edge_threshold_m at the region's depth). The skin
    region is cut at those steps (the farther pixel of each step); the nearest piece of at
    least crossed_min_rest_fraction of the region is the front forearm, the pieces behind it
    by more than the threshold (each >= min_piece_px, together >= crossed_min_rest_fraction:
    the visible parts of the occluded forearm, one on either side of the front one when they
    cross) are the other. The pixels on the cuts, and crumbs, go to the nearer of the two.
    None when the region holds no such step (forearms side by side at one depth: then the
    strips of split_crossed decide). Returns (front, back).
    """
    x, y, w, h = _rect(mask, rects)
    if w < 2 or h < 2:
        return None
    sub = mask[y:y + h, x:x + w]
    z = depth_image_m[y:y + h, x:x + w]
    valid = sub & (z > 0)
    n = int(np.count_nonzero(valid))
    if n < 40:
        return None
    # The farther pixel of each 4-neighbour step larger than one surface allows is cut.
    cut = np.zeros_like(valid)
    dx = z[:, 1:] - z[:, :-1]
    step = valid[:, 1:] & valid[:, :-1] & (np.abs(dx) > edge_threshold_m)
    cut[:, 1:] |= step & (dx > 0)
    cut[:, :-1] |= step & (dx < 0)
    dy = z[1:, :] - z[:-1, :]
    step = valid[1:, :] & valid[:-1, :] & (np.abs(dy) > edge_threshold_m)
    cut[1:, :] |= step & (dy > 0)
    cut[:-1, :] |= step & (dy < 0)
    if not cut.any():
        return None
    keep = valid & ~cut
    k, lab, stats, _ = cv2.connectedComponentsWithStats(keep.view(np.uint8), connectivity=4)
    if k < 3:
        return None
    areas = stats[1:, cv2.CC_STAT_AREA]
    big = [i + 1 for i in np.flatnonzero(areas >= min_piece_px)]
    if len(big) < 2:
        return None
    med = {i: float(np.median(z[lab == i])) for i in big}
    min_front = config.crossed_min_rest_fraction * n
    fronts = [i for i in big if areas[i - 1] >= min_front]
    if not fronts:
        return None
    front = min(fronts, key=lambda i: med[i])
    back = [i for i in big if i != front and med[i] > med[front] + edge_threshold_m]
    if sum(int(areas[i - 1]) for i in back) < min_front:
        return None
    f_mask = lab == front
    b_mask = np.isin(lab, back)
    # the rest (cut pixels, crumbs, pieces at neither depth) to the nearer of the two in the image
    df = cv2.distanceTransform((~f_mask).view(np.uint8), cv2.DIST_L2, 3)
    db = cv2.distanceTransform((~b_mask).view(np.uint8), cv2.DIST_L2, 3)
    f_mask = sub & (f_mask | (~b_mask & (df <= db)))
    b_mask = sub & ~f_mask
    out = []
    for m in (f_mask, b_mask):
        full = np.zeros_like(mask)
        full[y:y + h, x:x + w] = m
        out.append(full)
    return out[0], out[1]
