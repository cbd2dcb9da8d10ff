"""Paper II-F: iterative moment fit of each part's 3D points and the seven-ellipsoid reverse-tree model.

The fit follows Cheung et al. (2000) [17] — mean and covariance of the points, an ellipsoid from
them, re-fit on the points inside the current ellipsoid until the set is stable — adapted to a
depth camera, which sees only the front half of each part's surface, sampled uniformly over the
part's image (one point per pixel). For that sampling the moments have a closed form (ours,
derived by mapping the ellipsoid to the unit sphere, where the visible cap sampled uniformly over
its projected disc has lateral variance 1/4, depth variance 1/18 and mean depth 2/3 in front of
the centre):

    lateral block   Q_pp = 4 C_pp, cross terms Q_pv = 4 C_pv (exact, depth noise free)
    depth extent    d^2 = 18 (C_vv - C_pv' C_pp^-1 C_pv - sigma_noise^2)
    depth term      Q_vv = d^2 + 4 C_pv' C_pp^-1 C_pv
    centre          c = mean + (2/3) d v

where C is the points' covariance in a frame whose third axis v is the line of sight through
their mean and Q = R diag(r^2) R'. (A solid ellipsoid's moments, as used by [17] on voxels,
would give r = sqrt(5) sigma; a front surface seen per pixel gives r = 2 sigma laterally.)
The depth extent d is the one quantity the camera measures poorly (a few centimetres of sensor
noise at 3 m); when it is implausible it is replaced from anthropometry (ellipsoid_config.DEPTH_RATIO), as
the depth extent of a section of that depth/breadth ratio turned as the measured slope C_pv says
(section_depth2; the projected breadth times the ratio under-read turned trunks' yaws).
A trunk facing the camera takes its centre from that anthropometric depth even where its depth
extent is measured (EllipsoidConfig.anthropometric_centre_parts): the grazing rims that carry the
measured extent are the pixels a depth camera and the segmentation lose first.
Beyond max_points_per_part a trunk's points are block means, each weighted by its pixels
(block_points), so the sampling stays one point per pixel in effect.
Where arms in front hide most of the lower trunk's flanks (hands clasped in front of the belly),
the cap moments' assumption of a whole visible front fails: the section is then as broad as its
widest measured rows, and its centre lies behind each visible point by that section's front
surface there (EllipsoidConfig.hidden_flank_share; section_geometry).
The trunks' yaw about the vertical is then turned to their front-surface profile, the shoulders'
band or the pelvis band (trunk_yaw_steps.py): the moments alone turn a trunk by degrees wherever
its surface is not an ellipsoid's.
The options and anthropometric constants are ellipsoid_config.py, the reverse-tree model
reverse_tree.py; both are re-exported here.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.body import MODEL_PARTS, PART_LABELS, Ellipsoid
from kinect_io.frames import CameraIntrinsics
from woz_console.perception.ellipsoid_config import OCCLUDERS, EllipsoidConfig
from woz_console.perception.part_points import _PartCrop, clip_symmetric, hidden_flank_breadth
from woz_console.perception.section_geometry import hidden_flank_centre, hidden_flank_quadric, section_depth2
from woz_console.perception.trunk_facing import facing_normal, trunk_yaw_deg
from woz_console.perception.trunk_yaw_steps import NotedEllipsoid as NotedEllipsoid
from woz_console.perception.trunk_yaw_steps import (_trunk_axis_px, _trunk_midline_px, _with_pelvis_yaw,
                                                     _with_profile_yaw)
from woz_console.perception.trunk_yaw_steps import pelvis_band_yaw as pelvis_band_yaw


@dataclass(frozen=True)
class FitFailure:
    """An ellipsoid could not be fitted (falsy); reason says why."""

    reason: str

    def __bool__(self) -> bool:
        return False


def fit_ellipsoid(points_cam_m: np.ndarray, *, noise_var_m2: float = 0.0, part: str = "",
                  config: EllipsoidConfig = EllipsoidConfig(),
                  up_cam: np.ndarray | None = None,
                  counts: np.ndarray | None = None,
                  section_half_breadth_m: float | None = None) -> Ellipsoid | FitFailure:
    """Fit one part's visible-surface points with the iterative moment method.

    Args:
        points_cam_m: (N, 3) points in the camera frame, metres, one per pixel of the part.
        noise_var_m2: variance of the depth noise along the line of sight (m^2).
        part: the part's name (selects the anthropometric depth ratio).
        up_cam: the vertical; for config.vertical_parts the depth ratio is checked against
            the breadth across it (without it, against the smaller lateral extent).
        counts: (N,) pixels each point stands for (block_points' block means; default one
            each): its weight, and its depth noise is noise_var_m2 / count.
        section_half_breadth_m: for config.anthropometric_depth_parts, the section's measured
            half-breadth when its flanks are hidden (EllipsoidConfig.hidden_flank_share): the
            centre is placed behind the visible points by that section's front surface.
    Returns:
        The ellipsoid (axes ordered by decreasing radius, R right-handed) or a FitFailure.
    """
    pts = np.asarray(points_cam_m, dtype=np.float64).reshape(-1, 3)
    good = np.isfinite(pts).all(axis=1) & (pts[:, 2] > 0)
    pts = pts[good]
    n_px = None if counts is None else np.asarray(counts, np.float64)[good]
    if len(pts) < config.min_points:
        return FitFailure(f"too few points ({len(pts)} < {config.min_points})")
    keep = np.ones(len(pts), dtype=bool)
    result: tuple[np.ndarray, np.ndarray, np.ndarray] | FitFailure = FitFailure("no iteration")
    for _ in range(config.max_iterations):
        if keep.sum() < config.min_points:
            break
        used = keep
        result = _moment_fit(pts[keep], noise_var_m2, part, config, up_cam,
                             None if n_px is None else n_px[keep])
        if isinstance(result, FitFailure):
            return result
        center, Q, _ = result
        diff = pts - center
        s2 = ((diff @ np.linalg.inv(Q)) * diff).sum(axis=1)
        gate = config.gate_cylinder if config.shapes.get(part, "ellipsoid") == "cylinder" else config.gate
        new_keep = s2 <= gate ** 2
        changed = int(np.count_nonzero(new_keep != keep))
        keep = new_keep
        if changed <= config.stable_fraction * len(pts):
            break
    if isinstance(result, FitFailure):
        return result
    if (part in config.anthropometric_centre_parts and part not in config.anthropometric_depth_parts
            and up_cam is not None and _faces_camera(result[0], result[1], up_cam, config.facing.max_yaw_deg)):
        # the centre behind the points by the anthropometric depth (the gate above used the
        # measured one: the same point set and quadric as without this)
        result = (result[2], result[1], result[2])
    if section_half_breadth_m is not None:
        # the hidden-flank centre once, on the points the moments settled on (the gate above
        # tests each point against the moments' own centre and quadric, which agree)
        result = _moment_fit(pts[used], noise_var_m2, part, config, up_cam,
                             None if n_px is None else n_px[used], section_half_breadth_m)
        if isinstance(result, FitFailure):
            return result
    center, Q, _ = result
    return _ellipsoid_from_quadric(center, Q)


def _faces_camera(center: np.ndarray, Q: np.ndarray, up_cam: np.ndarray, max_yaw_deg: float) -> bool:
    """Whether a trunk fit (centre, quadric) is turned from the line of sight by at most max_yaw_deg."""
    e = _ellipsoid_from_quadric(center, Q)
    up = np.asarray(up_cam, float)
    return abs(trunk_yaw_deg(facing_normal(e, up)[0], e.center_m, up)) <= max_yaw_deg


def _cap_moments(h: float, shape: str = "ellipsoid") -> tuple[float, float, float]:
    """(lateral variance, depth mean, depth variance) of the unit shape's visible front surface.

    The visible part ends at the contour, h = r / D in front of the centre (h = 0 for an
    orthographic view). "ellipsoid": the unit sphere's cap, points uniform over the projected
    disc: lateral variance (1 - h^2) / 4, depth w = sqrt(1 - rho^2) with w^2 uniform on
    [h^2, 1]. "cylinder": a unit circular cylinder seen side-on (axis across the line of sight),
    points uniform over the projected rectangle: lateral x uniform on [-a, a], a = sqrt(1 - h^2),
    depth w = sqrt(1 - x^2). Elliptic shapes are affine images of these, so the same constants hold.
    """
    if shape == "cylinder":
        a = float(np.sqrt(1.0 - h * h))
        kappa = a * a / 3.0
        mu_w = (a * h + float(np.arcsin(a))) / (2.0 * a)
        var_w = 1.0 - a * a / 3.0 - mu_w * mu_w
        return kappa, mu_w, var_w
    kappa = (1.0 - h * h) / 4.0
    mu_w = (2.0 / 3.0) * (1.0 - h ** 3) / (1.0 - h * h)
    var_w = (1.0 + h * h) / 2.0 - mu_w * mu_w
    return kappa, mu_w, var_w


def _moment_fit(pts: np.ndarray, noise_var_m2: float, part: str, config: EllipsoidConfig,
                up_cam: np.ndarray | None = None,
                counts: np.ndarray | None = None,
                section_half_breadth_m: float | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | FitFailure:
    """(centre, quadric Q, the centre by the anthropometric depth) of the points, or a FitFailure.

    The third is the centre for config.anthropometric_centre_parts (behind the points' mean by
    the depth of a section of the anthropometric ratio at the measured breadth, turned as the
    slope says); for other parts it is the centre.
    """
    # A pixel covers an area ~ z^2 of the surface's projection: weighting by z^2 makes the
    # perspective samples uniform over the projected disc, as the cap moments assume.
    weights = pts[:, 2] ** 2 if counts is None else counts * pts[:, 2] ** 2
    weights = weights / weights.sum()
    if counts is not None:
        # a block mean of n pixels carries 1/n of a pixel's depth noise
        noise_var_m2 = noise_var_m2 * float(weights @ (1.0 / counts))
    mean = weights @ pts
    v = mean / np.linalg.norm(mean)
    W = _view_basis(v)
    local = (pts - mean) @ W  # columns: lateral a, lateral b, along the line of sight
    C = (local * weights[:, None]).T @ local
    Cpp, Cpv, Cvv = C[:2, :2], C[:2, 2], C[2, 2]
    lat_eig = np.linalg.eigvalsh(Cpp)
    if lat_eig[0] <= 1e-10:
        return FitFailure("degenerate points (a line or a single pixel column)")
    explained = float(Cpv @ np.linalg.inv(Cpp) @ Cpv)
    noise = noise_var_m2 if config.correct_noise else 0.0
    resid = Cvv - explained - noise  # depth variance not explained by the lateral position
    lo, hi = config.depth_ratio_ranges.get(part, config.depth_ratio_range)
    shape = config.shapes.get(part, "ellipsoid")
    breadth_var = float(lat_eig[0])
    across = np.linalg.eigh(Cpp)[1][:, 0]
    if up_cam is not None and part in config.vertical_parts:
        # the breadth across the vertical, in the view plane
        u = W[:, :2].T @ np.asarray(up_cam, float)
        if np.linalg.norm(u) > 1e-3:
            across = np.array([-u[1], u[0]]) / np.linalg.norm(u)
            breadth_var = float(across @ Cpp @ across)
    # the depth's slope against the across direction (the section's turn, see section_depth2)
    slope = float(across @ Cpv) / breadth_var
    h = 0.0
    for _ in range(4):  # perspective: the cap ends at h = d / distance in front of the centre
        kappa, mu_w, var_w = _cap_moments(h, shape)
        r_lat_min = float(np.sqrt(breadth_var / kappa))
        depth2 = resid / var_w
        if part in config.anthropometric_depth_parts:
            # never measured: the depth of a section of the anthropometric ratio, turned as its slope says
            depth2 = section_depth2(r_lat_min ** 2, slope, config.depth_ratio.get(part, 1.0))
        elif not (lo * r_lat_min) ** 2 <= depth2 <= (hi * r_lat_min) ** 2:
            # implausible (an arm or mixed pixels behind one side): the slope is suspect as well, so
            # the ratio x the projected breadth, which does not turn the section further (the
            # turned section's depth read upper trunks with an arm across them 20-25 deg too far
            # turned: oracle labels, tuning seeds 1-3)
            depth2 = (config.depth_ratio.get(part, 1.0) * r_lat_min) ** 2
        d = float(np.sqrt(depth2))
        dist = float(np.linalg.norm(mean)) + mu_w * d
        h_new = min(d / dist, 0.5)
        if abs(h_new - h) < 1e-4:
            break
        h = h_new
    Q_local = np.empty((3, 3))
    Q_local[:2, :2] = Cpp / kappa
    Q_local[:2, 2] = Q_local[2, :2] = Cpv / kappa
    Q_local[2, 2] = depth2 + explained / kappa
    Q = W @ Q_local @ W.T
    center = mean + mu_w * d * v
    anthro_center = center
    if part in config.anthropometric_centre_parts and part not in config.anthropometric_depth_parts:
        d_anthro = float(np.sqrt(section_depth2(r_lat_min ** 2, slope, config.depth_ratio.get(part, 1.0))))
        anthro_center = mean + mu_w * d_anthro * v
    if (section_half_breadth_m is not None and part in config.anthropometric_depth_parts
            and r_lat_min < config.hidden_flank_spread_max * section_half_breadth_m):
        ratio = config.depth_ratio.get(part, 1.0)
        if config.hidden_flank_section:
            Q = W @ hidden_flank_quadric(Cpp / kappa, Cpv / kappa, across, slope, section_half_breadth_m,
                                          ratio) @ W.T
        behind = hidden_flank_centre(local, weights, across, slope, section_half_breadth_m, ratio)
        center = mean + behind * v
        anthro_center = center
    return center, Q, anthro_center


def _view_basis(v: np.ndarray) -> np.ndarray:
    """Orthonormal columns (e1, e2, v): e1 roughly camera x, e2 roughly camera y."""
    e1 = np.array([v[2], 0.0, -v[0]])  # (0, 1, 0) x v, written out (np.cross is slow on 3-vectors)
    e1 /= np.sqrt(e1 @ e1)
    e2 = np.array([v[1] * e1[2] - v[2] * e1[1], v[2] * e1[0] - v[0] * e1[2], v[0] * e1[1] - v[1] * e1[0]])
    return np.stack([e1, e2, v], axis=1)


def _ellipsoid_from_quadric(center: np.ndarray, Q: np.ndarray, *, estimated: bool = False) -> Ellipsoid:
    evals, evecs = np.linalg.eigh(0.5 * (Q + Q.T))
    order = np.argsort(evals)[::-1]
    radii = np.sqrt(np.clip(evals[order], 1e-12, None))
    R = evecs[:, order]
    if np.linalg.det(R) < 0:
        R[:, 2] *= -1.0
    return Ellipsoid(center, radii, R, estimated)


def fit_parts(depth_m: np.ndarray, labels: np.ndarray, intrinsics: CameraIntrinsics, *,
              config: EllipsoidConfig = EllipsoidConfig(), up_cam: np.ndarray | None = None
              ) -> tuple[dict[str, Ellipsoid | FitFailure], dict[str, np.ndarray]]:
    """Fit every model part of a label image (no estimation of missing ones); up_cam: see fit_ellipsoid.

    Returns (part -> Ellipsoid or FitFailure, part -> the (N, 3) points it was fitted to).
    """
    fits: dict[str, Ellipsoid | FitFailure] = {}
    points: dict[str, np.ndarray] = {}
    hidden_share: dict[str, float] = {}  # per trunk, the share of its rows with an end hidden by an arm
    midline = _trunk_midline_px(labels) if config.symmetric_trunks else None
    occluders_full: dict[tuple[int, ...], np.ndarray] = {}
    for name in MODEL_PARTS:
        label = int(PART_LABELS[name])
        fill_from = OCCLUDERS.get(name, ())
        crop = _PartCrop.of(depth_m, labels, label, fill_from)
        if crop is None:
            pts, counts = np.zeros((0, 3)), None
        else:
            mask = crop.mask
            if fill_from and midline is not None and name in config.vertical_parts:
                if fill_from not in occluders_full:
                    occluders_full[fill_from] = np.isin(labels, fill_from)
                clipped = clip_symmetric(mask, occluders_full[fill_from], (crop.x, crop.y), midline)
                if not np.array_equal(clipped, mask):
                    mask = clipped
            pts, counts = _points(crop, mask, intrinsics, config, name)
        section_hb = None
        if crop is not None and fill_from and name in config.anthropometric_depth_parts \
                and config.hidden_flank_share is not None:
            share, hb = hidden_flank_breadth(crop, labels, fill_from, depth_m, intrinsics.fx,
                                             behind_m=config.facing.occluder_behind_m,
                                             percentile=config.hidden_flank_percentile,
                                             min_share=config.hidden_flank_share)
            hidden_share[name] = share
            if share >= config.hidden_flank_share and hb > 0:
                section_hb = hb
        noise = 0.0
        if config.correct_noise and len(pts):
            # from the part's own pixels (filled ones are interpolated, noise free)
            noise = crop.noise_var_m2(depth_m)
        fit = fit_ellipsoid(pts, noise_var_m2=noise, part=name, config=config, up_cam=up_cam, counts=counts,
                            section_half_breadth_m=section_hb)
        if midline is not None and name in config.vertical_parts and crop is not None and mask is not crop.mask:
            # The clipped slice gives the orientation; its centre would sit too near (a slice
            # narrower than the trunk shows less of its depth), so the centre is the full fit's.
            # (Where no row was clipped the two fits are the same: not repeated.)
            full_pts, full_counts = _points(crop, crop.mask, intrinsics, config, name)
            full = fit_ellipsoid(full_pts, noise_var_m2=noise, part=name, config=config, up_cam=up_cam,
                                 counts=full_counts, section_half_breadth_m=section_hb)
            if isinstance(full, Ellipsoid) and isinstance(fit, Ellipsoid):
                fit = Ellipsoid(full.center_m, fit.radii_m, fit.R, fit.estimated)
            elif isinstance(full, Ellipsoid):
                fit = full
            pts = full_pts
        fits[name] = fit
        points[name] = pts
    if config.facing_profile_weight > 0 and up_cam is not None:
        up = np.asarray(up_cam, float)
        axis = _trunk_axis_px(fits, up, intrinsics)
        for name in config.vertical_parts:
            if isinstance(fits.get(name), Ellipsoid):
                fits[name], profile = _with_profile_yaw(
                    fits[name], depth_m, labels, int(PART_LABELS[name]), intrinsics, up, name, config, axis,
                    midline if midline is not None or not (config.profile_midline_parts or config.shoulder_band_parts)
                    else _trunk_midline_px(labels))
                if name not in config.pelvis_yaw_parts:
                    continue
                if hidden_share.get(name, 0.0) >= config.pelvis_yaw_min_share:
                    if profile is None or config.pelvis_yaw_when_profiled:
                        fits[name] = _with_pelvis_yaw(fits[name], depth_m, labels, intrinsics, up, name, config,
                                                      profile, axis)
                elif config.pelvis_visible_agree_deg is not None:
                    fits[name] = _with_pelvis_yaw(fits[name], depth_m, labels, intrinsics, up, name, config,
                                                  profile, axis, visible_agree_deg=config.pelvis_visible_agree_deg)
    return fits, points


def _points(crop: _PartCrop, mask: np.ndarray, intrinsics: CameraIntrinsics, config: EllipsoidConfig,
            name: str) -> tuple[np.ndarray, np.ndarray | None]:
    """A part's points and the pixels each stands for: block means for config.block_parts, else the lattice."""
    if name in config.block_parts:
        return block_points(crop.depth_m, mask, (crop.x, crop.y), intrinsics, config.max_points_per_part)
    return crop.points(mask, intrinsics, config.max_points_per_part), None


def block_points(depth_m: np.ndarray, mask: np.ndarray, origin: tuple[int, int], intrinsics: CameraIntrinsics,
                 max_points: int) -> tuple[np.ndarray, np.ndarray | None]:
    """((M, 3) points_cam_m, (M,) pixel counts): mask's pixels, as the 3D means of s x s pixel blocks when they are more than max_points.

    The blocks tile the image from its origin (s = ceil(sqrt(n / max_points))), so the result
    does not depend on the crop; each block's mean is its pixels' exact 3D centroid (the
    backprojection is linear in u z, v z and z). A block cut by the silhouette stands for the
    pixels it holds (its count), so edge columns count as much as with every pixel.
    depth_m, mask: the part's crop at image offset origin (x, y). counts None: one per pixel.
    """
    n = int(np.count_nonzero(mask))
    x0, y0 = origin
    if n <= max_points:
        vs, us = np.nonzero(mask)
        return intrinsics.backproject(us + x0, vs + y0, depth_m[vs, us]), None
    s = int(np.ceil(np.sqrt(n / max_points)))
    # the crop padded to whole blocks of the image's tiling; per block: pixels, sum z, u z, v z
    h, w = mask.shape
    ph, pw = y0 % s, x0 % s
    nr, nc = -(-(h + ph) // s), -(-(w + pw) // s)
    # 4 channels (pixel, z, u z, v z); cv2's area resampling by a whole factor is the block mean
    stack = np.zeros((nr * s, nc * s, 4), np.float32)
    z = np.where(mask, depth_m, 0.0).astype(np.float32)
    stack[ph:ph + h, pw:pw + w, 0] = mask
    stack[ph:ph + h, pw:pw + w, 1] = z
    stack[ph:ph + h, pw:pw + w, 2] = z * np.arange(x0, x0 + w, dtype=np.float32)[None, :]
    stack[ph:ph + h, pw:pw + w, 3] = z * np.arange(y0, y0 + h, dtype=np.float32)[:, None]
    means = cv2.resize(stack, (nc, nr), interpolation=cv2.INTER_AREA).reshape(-1, 4).astype(np.float64)
    held = means[:, 0] > 0.5 / (s * s)
    cnt = np.rint(means[held, 0] * (s * s))
    sz, suz, svz = (means[held, k] for k in (1, 2, 3))  # each / s^2: the ratios below do not mind
    pts = np.stack([(suz - intrinsics.cx * sz) / intrinsics.fx, (svz - intrinsics.cy * sz) / intrinsics.fy, sz],
                   axis=1) / means[held, :1]
    return pts, cnt
