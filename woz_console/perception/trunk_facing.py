"""A trunk's yaw from its front-surface profile, row by row (the frontal-plane estimate for the trunk features).

docs/nisa_definitions.md measures a trunk's orientation by "the normal of its frontal plane,
e.g. from the ellipsoid's thin axis or the shoulder / hip line". The moment ellipsoid's thin
axis (paper II-F) is a weak yaw estimator for a front-only surface: the yaw enters a trunk's
visible moments only through the small depth difference between its two halves (~2.5 mm per
degree across a chest), and anything that is not an ellipsoid — a flat sternum, the shoulders'
round tops, a belt line, one flank hidden by an arm — moves the thin axis by degrees (oracle
labels, noise-free renders: 2-5 deg on trunks facing the camera). This module measures the
same frontal plane directly, per horizontal slice of the trunk:

  A trunk is symmetric about its sagittal plane. Seen from the camera, an image row of the
  trunk is bounded by its two contour points; their bisecting ray passes through the slice's
  centre O. Turned by a small yaw theta, the front surface crosses that ray with slope
  tan(phi), phi = theta (1 - b / rho), where b is the slice's half-depth (centre to front) and
  rho the front's radius of curvature (an ellipse: 1 - b^2/a^2; a flat front: 1; a circle: 0,
  no yaw is measurable). The slope and the curvature (rho = 1 / 2|c2|) come from a quadratic
  fit of the row's depth against its lateral position about the bisecting ray, which a
  one-sided or central gap in the points does not bias; b from the anthropometric depth/breadth
  ratio (ANSUR II, see ellipsoid_config.DEPTH_RATIO) times the row's measured half-breadth.

Only rows whose two ends are the trunk's own silhouette count: where an arm (or the image
border) bounds a row, its true contour is hidden and the bisector unknown. A trunk leaning
sideways is cut across its own image axis instead of along the rows (a row would cross its
ends obliquely). The small-yaw relation holds to ~20 deg; beyond, the caller keeps the moment
fit's thin axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.body import Ellipsoid
from kinect_io.frames import CameraIntrinsics


@dataclass(frozen=True)
class FacingConfig:
    """Options of the front-profile yaw (ours; thresholds derived as cited)."""

    # A row must hold at least this many trunk pixels with depth (fewer: its slope is noise);
    # at 3.5 m a chest 0.33 m broad spans ~50 px, a lower trunk ~45 px.
    min_row_px: int = 10
    # At least this many usable rows, else no estimate: 3, the fewest whose median slope (the
    # outlier_mad test) rejects one outlying row. Arms across the chest (grasping the other
    # elbow, a hand to the chin) leave an upper trunk only 3-4 rows bounded by its own contour,
    # where the moments alone read it 5-12 deg off (was 5; oracle labels,
    # tuning seeds 1-3, 108 holds x 5 frames: the 7 holds that changed all moved nearer the
    # truth, holds whose median upper yaw is off by > 3 deg 19 -> 17 %, level over all frames
    # 89.1 -> 90.2 %; confirmed on seeds 4-6, not used to choose it: > 3 deg 19 -> 16 %, level
    # 94.3 -> 94.8 %).
    min_rows: int = 3
    # The slope is fitted over the central share of each row's half-width: the flanks hold the
    # silhouette's mixed pixels and, on a real Kinect, its lost readings (Khoshelham &
    # Elberink 2012: edge readings are the least reliable).
    window: float = 0.8
    # The shape factor 1 - b/rho is clipped to this range: 1 = a flat front; near 0 (a nearly
    # round section) the slope says little and a noisy curvature would inflate the yaw.
    factor_range: tuple[float, float] = (0.2, 1.0)
    # Rows whose slope lies beyond this many robust standard deviations (MAD) of the median
    # are dropped (a row crossing a hand or a hem).
    outlier_mad: float = 3.5
    # An arm pixel beyond a slice's end counts as hiding the trunk's contour only when it is not
    # more than this farther than the slice's end pixel (an arm hanging beside or behind the
    # trunk hides nothing; None = every arm pixel hides). Ours: 0.03 m, about one Kinect v1 depth
    # quantisation step at 3 m (~2.85e-3 z^2 m: Khoshelham & Elberink 2012), so that an arm at the
    # rim's own depth still counts as hiding it.
    occluder_behind_m: float | None = 0.03
    # Beyond this yaw the small-yaw relation fails (the visible surface wraps onto one flank):
    # the caller keeps the moment fit. Paper II-A's classes change at 3 and 15 deg.
    max_yaw_deg: float = 20.0


@dataclass(frozen=True)
class FacingEstimate:
    """Yaw (deg, + = turned toward the person's left) and its facing normal (horizontal, toward the camera)."""

    yaw_deg: float
    normal_cam: np.ndarray
    n_rows: int
    shape_factor: float
    slope_deg: float = 0.0  # the front surface's slope at the bisecting rays (phi)
    n_slices: int = 0  # the part's slices (used or not)


@dataclass(frozen=True)
class FacingFailure:
    """No front-profile estimate (falsy); reason says why."""

    reason: str
    n_slices: int = 0  # the part's slices (0: none were cut)
    n_rows: int = 0  # the slices a fit used (0: it failed before or without any)

    def __bool__(self) -> bool:
        return False


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def toward_robot_dir(point_cam: np.ndarray, up_cam: np.ndarray) -> np.ndarray:
    """Horizontal unit vector from a point on the person to the camera (the robot)."""
    up = _unit(np.asarray(up_cam, float))
    p = -np.asarray(point_cam, float)
    return _unit(p - (p @ up) * up)


def trunk_yaw_deg(facing_normal_cam: np.ndarray, trunk_center_cam: np.ndarray, up_cam: np.ndarray) -> float:
    """Signed yaw (deg) about the vertical between the trunk's facing normal and the line of sight.

    The normal is taken as a line (an ellipsoid has no front): oriented toward the camera, so
    the result is in [-90, 90]. Positive = the trunk turned toward the person's left.
    """
    up = _unit(np.asarray(up_cam, float))
    toward = toward_robot_dir(trunk_center_cam, up)
    n = np.asarray(facing_normal_cam, float)
    n = n - (n @ up) * up
    if np.linalg.norm(n) < 1e-9:
        return 90.0  # the "normal" is vertical: the trunk is lying down, not facing anyone
    n = _unit(n)
    if n @ toward < 0:
        n = -n
    # Rotation from the line of sight to the normal about up; the person's left = up x toward.
    return float(np.degrees(np.arctan2(np.cross(toward, n) @ up, n @ toward)))


def vertical_axis(e: Ellipsoid, up_cam: np.ndarray) -> tuple[np.ndarray, float, int]:
    """The ellipsoid axis nearest the vertical (pointing up), its radius and its column index."""
    k = int(np.argmax(np.abs(e.R.T @ up_cam)))
    axis = e.R[:, k] if e.R[:, k] @ up_cam >= 0 else -e.R[:, k]
    return axis, float(e.radii_m[k]), k


def facing_normal(e: Ellipsoid, up_cam: np.ndarray) -> tuple[np.ndarray, float]:
    """(thin horizontal axis = frontal-plane normal, toward the camera; thin/broad radius ratio)."""
    up = _unit(np.asarray(up_cam, float))
    _, _, k_up = vertical_axis(e, up)
    others = [k for k in range(3) if k != k_up]
    thin, broad = sorted(others, key=lambda k: e.radii_m[k])
    n = e.R[:, thin]
    if n @ -e.center_m < 0:
        n = -n
    return n, float(e.radii_m[thin] / e.radii_m[broad])


def rotate_about_vertical(e: Ellipsoid, up_cam: np.ndarray, delta_deg: float) -> Ellipsoid:
    """The ellipsoid turned by delta_deg about the vertical through its centre (its yaw + delta_deg)."""
    u = _unit(np.asarray(up_cam, float))
    a = np.radians(delta_deg)
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    Rz = np.eye(3) + np.sin(a) * K + (1.0 - np.cos(a)) * (K @ K)
    return Ellipsoid(e.center_m, e.radii_m, Rz @ e.R, e.estimated)


@dataclass(frozen=True)
class _Slices:
    """A part's pixels binned into one-pixel slices across its image axis (rows when it is upright)."""

    us: np.ndarray  # (N,) pixel columns of the part's pixels
    vs: np.ndarray  # (N,) pixel rows
    bin: np.ndarray  # (N,) slice index of each pixel (0 = the part's top)
    clean: np.ndarray  # (B,) bool: the slice is bounded on both sides by the part's own contour
    mid_uv: np.ndarray  # (B, 2) the slice's midpoint between its contours, pixels
    width_px: np.ndarray  # (B,) the slice's width between its contours, pixels


def _slices(labels: np.ndarray, label: int, occluders: tuple[int, ...],
            axis_px: tuple[float, float] = (0.0, -1.0), depth_m: np.ndarray | None = None,
            behind_m: float | None = None,
            midline_px: tuple[tuple[float, float], tuple[float, float]] | None = None) -> _Slices | None:
    """Bin a part's pixels into slices perpendicular to axis_px (its image axis, (du, dv) pointing up).

    A slice's end is the part's silhouette when the pixel just beyond it (and, for slices
    oblique to the rows, the next one: a slanted slice's neighbour may be a staircase step of
    the part's own outline) is neither an occluder (an arm in front of the trunk hides its true
    contour there) nor off the image. With depth_m and behind_m, an occluder pixel more than
    behind_m farther than the slice's end pixel is behind the part there (an arm hanging beside
    or behind the trunk): it hides nothing, so that end is the part's own silhouette.
    With midline_px (two image points of the trunk's midline), a slice with a hidden end is
    bisected where it crosses the midline instead, its half-width the longer of its two sides
    from there (the hidden end lies at least that far out), and counts as clean.
    """
    H, W = labels.shape
    a = np.asarray(axis_px, float)
    a = a / np.linalg.norm(a)
    p = np.array([-a[1], a[0]])  # across the part, toward image right when it is upright
    # on the part's bounding box (np.nonzero over the full frame cost ~1 ms); the same pixels in
    # the same (row-major) order
    x0, y0, w, h = cv2.boundingRect((labels == label).view(np.uint8))
    if w == 0:
        return None
    vs, us = np.nonzero(labels[y0:y0 + h, x0:x0 + w] == label)
    vs += y0
    us += x0
    s = us * a[0] + vs * a[1]
    t = us * p[0] + vs * p[1]
    s_top = float(s.max())
    b = np.floor(s_top - s + 0.5).astype(np.int64)  # 0 = the top slice
    nb = int(b.max()) + 1
    lo = np.full(nb, np.inf)
    hi = np.full(nb, -np.inf)
    np.minimum.at(lo, b, t)
    np.maximum.at(hi, b, t)
    has = np.isfinite(lo)
    s_c = s_top - np.arange(nb, dtype=np.float64)
    clean = has.copy()
    for end, sign in ((lo, -1.0), (hi, 1.0)):
        t_e = np.where(has, end, 0.0)
        if depth_m is not None and behind_m is not None:
            ue = np.clip(np.rint(s_c * a[0] + t_e * p[0]).astype(np.int64), 0, W - 1)
            ve = np.clip(np.rint(s_c * a[1] + t_e * p[1]).astype(np.int64), 0, H - 1)
            z_end = depth_m[ve, ue]
        for step in ((1.0,) if abs(a[0]) < 1e-9 else (1.0, 2.0)):
            t_n = t_e + sign * step
            un = np.rint(s_c * a[0] + t_n * p[0]).astype(np.int64)
            vn = np.rint(s_c * a[1] + t_n * p[1]).astype(np.int64)
            inside = (un >= 0) & (un < W) & (vn >= 0) & (vn < H)
            un, vn = np.clip(un, 0, W - 1), np.clip(vn, 0, H - 1)
            hides = np.isin(labels[vn, un], occluders)
            if depth_m is not None and behind_m is not None:
                z_n = depth_m[vn, un]
                hides &= ~((z_end > 0) & (z_n > z_end + behind_m))
            clean &= inside & ~hides
    t_mid = 0.5 * (np.where(has, lo, 0.0) + np.where(has, hi, 0.0))
    width = np.where(has, np.where(has, hi, 0.0) - np.where(has, lo, 0.0) + 1.0, 0.0)
    if midline_px is not None:
        m0, m1 = np.asarray(midline_px[0], float), np.asarray(midline_px[1], float)
        d = m1 - m0
        if abs(d @ a) > 1e-6 * np.linalg.norm(d) + 1e-12:
            # where each slice (s = s_c) crosses the midline m0 + lam d
            t_line = (m0 + ((s_c - m0 @ a) / (d @ a))[:, None] * d) @ p
            hidden = has & ~clean & (t_line > lo) & (t_line < hi)
            t_mid = np.where(hidden, t_line, t_mid)
            width = np.where(hidden, 2.0 * np.maximum(t_line - np.where(has, lo, 0.0),
                                                      np.where(has, hi, 0.0) - t_line) + 1.0, width)
            clean = clean | hidden
    mid = np.stack([s_c * a[0] + t_mid * p[0], s_c * a[1] + t_mid * p[1]], axis=1)
    return _Slices(us, vs, b, clean, mid, width)


def _top_slices(sl: _Slices, share: float) -> _Slices:
    """The slices' top share (at least one): their pixels and per-slice arrays."""
    nb = max(1, int(np.ceil(share * len(sl.clean))))
    keep = sl.bin < nb
    return _Slices(sl.us[keep], sl.vs[keep], sl.bin[keep], sl.clean[:nb], sl.mid_uv[:nb], sl.width_px[:nb])


def clean_rows(labels: np.ndarray, label: int, occluders: tuple[int, ...]) -> np.ndarray:
    """(H,) bool: image rows where the part is bounded on both sides by its own silhouette."""
    sl = _slices(labels, label, occluders)
    out = np.zeros(labels.shape[0], bool)
    if sl is not None:
        top = int(sl.vs.min())
        out[top:top + len(sl.clean)] = sl.clean
    return out


def front_profile_yaw(depth_m: np.ndarray, labels: np.ndarray, label: int, intrinsics: CameraIntrinsics,
                      up_cam: np.ndarray, *, occluders: tuple[int, ...], depth_ratio: float,
                      axis_px: tuple[float, float] | None = None,
                      midline_px: tuple[tuple[float, float], tuple[float, float]] | None = None,
                      top_share: float | None = None,
                      config: FacingConfig = FacingConfig()) -> FacingEstimate | FacingFailure:
    """The yaw of one trunk part from its slices' front-surface slopes (see the module docstring).

    Args:
        depth_m, labels: the frame's depth (metres, 0 = none) and part labels.
        label: the trunk part's label.
        occluders: labels that may hide the trunk's contour (the arms): a slice bounded by one
            of them (or by the image border) is not used.
        depth_ratio: the trunk section's half-depth / half-breadth (anthropometric).
        axis_px: the trunk's axis in the image, (du, dv) pointing up: slices are cut across it,
            so that a trunk leaning sideways is cut across its own axis (a slice along the
            image rows would cross its end caps asymmetrically). Default: the image rows.
        midline_px: the trunk's midline in the image ((u, v), (u, v)): slices whose contour an
            arm hides are bisected where they cross it instead of dropped (see _slices).
        top_share: only the part's top share of slices (its first ceil(top_share x slices)
            along its axis): for an upper trunk, the shoulders' band above the forearms.
    """
    up = _unit(np.asarray(up_cam, float))
    sl = _slices(labels, label, occluders, axis_px if axis_px is not None else (0.0, -1.0),
                 depth_m=depth_m if config.occluder_behind_m is not None else None,
                 behind_m=config.occluder_behind_m, midline_px=midline_px)
    if sl is None:
        return FacingFailure("part not in the image")
    if top_share is not None:
        sl = _top_slices(sl, top_share)
    n_rows = len(sl.clean)
    z_all = depth_m[sl.vs, sl.us].astype(np.float64)
    has_z = z_all > 0
    if not has_z.any():
        return FacingFailure("no depth on the part", n_rows)
    z, rows_idx = z_all[has_z], sl.bin[has_z]
    P = intrinsics.backproject(sl.us[has_z], sl.vs[has_z], z)
    centre = P.mean(axis=0)
    # Per slice: the bisecting ray of its two contour points.
    ray = np.stack([(sl.mid_uv[:, 0] - intrinsics.cx) / intrinsics.fx, (sl.mid_uv[:, 1] - intrinsics.cy) / intrinsics.fy,
                    np.ones(n_rows)], axis=1)
    ray_h = ray - (ray @ up)[:, None] * up
    toward_r = -ray_h / np.linalg.norm(ray_h, axis=1, keepdims=True)
    left_r = np.cross(up, toward_r)
    t_pt, l_pt = toward_r[rows_idx], left_r[rows_idx]
    x = np.einsum("ij,ij->i", P, l_pt)  # lateral (person's left +) from the slice's bisecting ray
    w = np.einsum("ij,ij->i", P, t_pt)  # nearness to the camera along the slice's horizontal ray
    cnt = np.bincount(rows_idx, minlength=n_rows)
    zsum = np.bincount(rows_idx, weights=z, minlength=n_rows)
    zmed = np.where(cnt > 0, zsum / np.maximum(cnt, 1), 0.0)
    half_breadth = 0.5 * sl.width_px * zmed / intrinsics.fx
    ok = sl.clean & (cnt >= config.min_row_px)
    inside = np.abs(x) <= config.window * half_breadth[rows_idx]
    sel = inside & ok[rows_idx]
    if not sel.any():
        return FacingFailure("no trunk row bounded by its own silhouette on both sides", n_rows)
    ri, xs, ws = rows_idx[sel], x[sel], w[sel]
    # Per-row profile w = a + b x + c x^2 + e x^4 from its normal equations (sums by bincount).
    # The quartic term keeps b and c the values at the bisector: a section's curvature grows
    # toward its flanks (an ellipse's), and where a gap (a forearm in front) removes points on
    # one side only, an unmodelled even term would tilt the slope.
    powers = (0, 1, 2, 4)
    # x^k by products (a float power per point cost ~0.4 ms a call)
    x2 = xs * xs
    x4 = x2 * x2
    xk = {0: np.ones_like(xs), 1: xs, 2: x2, 3: x2 * xs, 4: x4, 5: x4 * xs, 6: x4 * x2, 8: x4 * x4}
    S = {k: np.bincount(ri, weights=xk[k], minlength=n_rows) for k in sorted({i + j for i in powers for j in powers})}
    T = [np.bincount(ri, weights=ws * xk[k], minlength=n_rows) for k in powers]
    good = (S[0] >= config.min_row_px) & ok
    idx = np.nonzero(good)[0]
    if len(idx) < config.min_rows:
        return FacingFailure(f"{len(idx)} trunk rows bounded by their own silhouette (< {config.min_rows})", n_rows)
    M = np.stack([np.stack([S[i + j] for j in powers], -1) for i in powers], -2)[idx]
    rhs = np.stack(T, -1)[idx]
    # scale-free conditioning test (x is in metres: x^8 sums are tiny)
    scale = np.sqrt(np.einsum("nii->ni", M))
    Mn = M / (scale[:, :, None] * scale[:, None, :])
    fine = np.linalg.cond(Mn) < 1e8
    idx, M, rhs = idx[fine], M[fine], rhs[fine]
    if len(idx) < config.min_rows:
        return FacingFailure("trunk rows too narrow for a profile fit", n_rows)
    coef = np.linalg.solve(M, rhs[..., None])[..., 0]
    slope, curv = coef[:, 1], coef[:, 2]
    med = float(np.median(slope))
    mad = 1.4826 * float(np.median(np.abs(slope - med))) + 1e-6
    keep = np.abs(slope - med) <= config.outlier_mad * mad
    if keep.sum() < config.min_rows:
        return FacingFailure("trunk rows' slopes disagree", n_rows)
    idx, slope, curv = idx[keep], slope[keep], curv[keep]
    # Rows weigh by their slope's precision (points x lateral spread^2).
    wt = S[2][idx] - S[1][idx] ** 2 / S[0][idx]
    phi = float(np.arctan(-(wt @ slope) / wt.sum()))  # w = a - tan(phi) x: see the docstring
    c2 = float(np.median(curv))
    b = depth_ratio * float(np.median(half_breadth[idx]))
    lo_f, hi_f = config.factor_range
    factor = float(np.clip(1.0 - 2.0 * b * abs(c2), lo_f, hi_f)) if c2 < 0 else hi_f
    theta_r = phi / factor
    # The yaw against the rows' (mean) bisecting ray, then against the line of sight to the centre.
    t_mean = _unit(toward_r[idx].mean(axis=0))
    l_mean = np.cross(up, t_mean)
    normal = np.cos(theta_r) * t_mean + np.sin(theta_r) * l_mean
    yaw = trunk_yaw_deg(normal, centre, up)
    if abs(yaw) > config.max_yaw_deg:
        return FacingFailure(f"yaw {yaw:.1f} deg beyond the small-yaw profile model", n_rows, len(idx))
    return FacingEstimate(yaw_deg=yaw, normal_cam=normal, n_rows=len(idx), shape_factor=factor,
                          slope_deg=float(np.degrees(phi)), n_slices=n_rows)
