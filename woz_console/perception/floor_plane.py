"""Paper II-C, step 1, the floor: the floor plane under the person (fitted from the depth image, a wall as a
cross-check) and its tracking frame to frame; the foreground cuts the person's feet from it by height."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics, RGBDFrame
from woz_console.perception.kinect_noise import kinect_disparity_step_m
from woz_console.perception.partial_sort import percentile
from woz_console.perception.segmentation_config import FloorConfig, ForegroundConfig

@dataclass(frozen=True, eq=False)
class FloorPlane:
    """A fitted floor: unit up vector in camera coordinates and the camera's height above it.

    Height of a camera-frame point p above the floor = up_cam . p + camera_height_m.
    """

    up_cam: tuple[float, float, float]
    camera_height_m: float
    n_inliers: int
    # Forward extent of the supporting points (m): a floor seen only as a thin far strip fixes
    # the floor's height there but hardly its tilt, so it should not define the vertical.
    depth_spread_m: float = 0.0
    support_cam_m: np.ndarray | None = None  # (N, 3) the supporting floor points, camera frame
    # The room's far wall, seen in the same fit (_far_wall): camera-frame unit normal (pointing
    # away from the camera) and offset, a point p on it where normal . p = offset_m; None: none.
    far_wall: tuple[float, float, float, float] | None = None

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (*self.up_cam, self.camera_height_m)

    def ray_dot_up(self, shape: tuple[int, int], intr: CameraIntrinsics, ds: int) -> np.ndarray:
        """(h, w) float32 up_cam . (pixel ray with z = 1) on a grid of every ds-th pixel: a
        point's height above the floor is z * this + camera_height_m (kept: the plane is reused
        frame after frame, track_floor)."""
        def make() -> np.ndarray:
            ru, rv = _rays(shape, intr, ds)
            n = self.up_cam
            return n[0] * ru + n[1] * rv + n[2]
        return self._kept(self._ray_cache, (shape, intr, ds), make)

    def ray_dot_wall(self, shape: tuple[int, int], intr: CameraIntrinsics, ds: int) -> np.ndarray:
        """(h, w) float32 far-wall normal . (pixel ray with z = 1) on a grid of every ds-th pixel:
        a reading z lies z * this - offset behind the wall (kept like ray_dot_up)."""
        def make() -> np.ndarray:
            ru, rv = _rays(shape, intr, ds)
            n = self.far_wall
            return n[0] * ru + n[1] * rv + n[2]
        return self._kept(self._wall_ray_cache, (shape, intr, ds), make)

    @cached_property
    def _wall_ray_cache(self) -> dict:
        return {}

    def support_pixels(self, shape: tuple[int, int], intr: CameraIntrinsics) -> tuple[np.ndarray, np.ndarray]:
        """(u, v) intp pixels of the supporting points inside an image of this shape (kept per
        shape and intrinsics: track_floor checks the same pixels frame after frame)."""
        def make() -> tuple[np.ndarray, np.ndarray]:
            sup = self.support_cam_m
            H, W = shape
            u = np.rint(intr.fx * sup[:, 0] / sup[:, 2] + intr.cx).astype(np.intp)
            v = np.rint(intr.fy * sup[:, 1] / sup[:, 2] + intr.cy).astype(np.intp)
            ok = (u >= 0) & (u < W) & (v >= 0) & (v < H)
            return u[ok], v[ok]
        return self._kept(self._support_cache, (shape, intr), make)

    @staticmethod
    def _kept(cache: dict, key, make):
        """cache[key], made on first use; a few entries at most (the downsampled grid and the
        full-resolution one), the cache emptied when full."""
        if key not in cache:
            if len(cache) >= 4:
                cache.clear()
            cache[key] = make()
        return cache[key]

    @cached_property
    def _ray_cache(self) -> dict:
        return {}

    @cached_property
    def _support_cache(self) -> dict:
        return {}

    @cached_property
    def support_near_z_m(self) -> float:
        """5th percentile of the supporting points' depth (where the floor was seen from); inf if none."""
        if self.support_cam_m is None or not len(self.support_cam_m):
            return math.inf
        return percentile(self.support_cam_m[:, 2], 5)


@dataclass(frozen=True)
class FloorFailure:
    reason: str

    def __bool__(self) -> bool:
        return False


def fit_floor_plane(depth_m: np.ndarray, intrinsics: CameraIntrinsics, *, config: FloorConfig,
                    exclude: np.ndarray | None = None) -> FloorPlane | FloorFailure:
    """RANSAC plane on the valid points of the lowest image rows whose normal is near camera -y.

    exclude: optional (H, W) bool of pixels not to use (e.g. the person).
    """
    h, w = depth_m.shape
    v0 = int(h * (1.0 - config.rows_fraction))
    step = max(1, config.grid_step_px)
    sub = depth_m[v0::step, ::step]
    vv, uu = np.mgrid[v0:h:step, 0:w:step]
    ok = sub > 0
    if exclude is not None:
        ok &= ~exclude[v0::step, ::step]
    if int(ok.sum()) < max(3, config.min_inliers):
        return FloorFailure(f"too few valid depth readings in the lowest rows ({int(ok.sum())})")
    pts = intrinsics.backproject(uu[ok], vv[ok], sub[ok])
    rng = np.random.default_rng(config.seed)
    m = pts.shape[0]
    # Seen from a robot ~1.2 m high the floor may fill only the last few dozen rows (from
    # ~2.6 m out): draw half the hypotheses from the lowest rows so it is found even then.
    # ... and the other half from the lowest valid points of each column (floor where visible).
    cols = uu[ok]
    rows = vv[ok]
    order = np.lexsort((-rows, cols))  # by column, lowest (largest v) first
    first = np.ones(order.size, bool)
    first[1:] = cols[order][1:] != cols[order][:-1]
    rank = np.arange(order.size) - np.maximum.accumulate(np.where(first, np.arange(order.size), 0))
    low = order[rank < config.low_points_per_column]
    idx = rng.integers(0, m, size=(config.iterations, 3))
    if low.size >= 3:
        half = config.iterations // 2
        idx[:half] = low[rng.integers(0, low.size, size=(half, 3))]
    p0, p1, p2 = pts[idx[:, 0]], pts[idx[:, 1]], pts[idx[:, 2]]
    n = np.cross(p1 - p0, p2 - p0)
    norm = np.linalg.norm(n, axis=1)
    good = norm > 1e-9
    n[good] /= norm[good, None]
    wall_plane = _wall_plane(depth_m, intrinsics, config) if config.wall_reference else None
    wall = wall_plane[0] if wall_plane is not None else None
    if wall is not None:
        # Walls are vertical: the floor's normal is perpendicular to the wall's (FloorConfig.wall_reference).
        n -= np.outer(n @ wall, wall)
        norm = np.linalg.norm(n, axis=1)
        good &= norm > 1e-6
        n[good] /= norm[good, None]
    n[n[:, 1] > 0] *= -1.0  # point up, i.e. towards camera -y
    cos_tilt = -n[:, 1]
    d = -np.einsum("ij,ij->i", n, (p0 + p1 + p2) / 3.0)  # camera height above the plane
    good &= cos_tilt >= math.cos(math.radians(config.max_tilt_deg))
    good &= (d >= config.min_camera_height_m) & (d <= config.max_camera_height_m)
    if not good.any():
        return FloorFailure("no horizontal plane below the camera in the lowest rows")
    n, d = n[good], d[good]
    signed = pts @ n.T + d[None, :]
    resid = np.abs(signed)
    tol = np.full(pts.shape[0], config.inlier_tol_m)
    inl_mask = resid < tol[:, None]
    counts = inl_mask.sum(axis=0)
    # The floor has (almost) nothing below it: a plane cutting through legs or furniture does.
    below = (signed < -config.below_margin_m).mean(axis=0)
    counts = np.where(below <= config.max_below_fraction, counts, 0)
    if counts.max() < config.min_inliers:
        return FloorFailure(f"no floor plane (best has {int(counts.max())} supporting points)")
    # (A table top is no floor: the floor's points lie below it, so the check above rejects it.)
    # A floor seen only in the last rows is a near-degenerate set (its points lie close to one
    # curve in y-z): planes tilted by 15 deg fit it as well as the true one and the noise picks
    # the winner. Among the hypotheses the data cannot tell apart (within near_best_fraction of
    # the most inliers) take the one nearest level: the robot mounts its Kinect near level.
    near = counts >= config.near_best_fraction * counts.max()
    best = int(np.argmax(np.where(near, cos_tilt[good], -2.0)))
    normal, height = n[best], float(d[best])
    # ... and that choice is only a starting point: its tilt is off by the camera's own pitch
    # when the data cannot tell (levellest in the camera frame), so least squares on its
    # inliers, re-selected each round, walk it to the plane the floor points support (measured
    # against the synthetic ground truth: FloorConfig.refine_iterations). Not on a strip too
    # shallow to fix the tilt (FloorConfig.refine_min_spread_m): there the prior stays.
    z_in = pts[np.abs(pts @ normal + height) < tol][:, 2]
    thin = z_in.size == 0 or percentile(z_in, 95) - percentile(z_in, 5) < config.refine_min_spread_m
    rounds = config.thin_refine_iterations if thin else config.refine_iterations
    max_step_deg = config.thin_refine_max_deg if thin else config.refine_max_deg
    for _ in range(rounds):
        inl = pts[np.abs(pts @ normal + height) < tol]
        if inl.shape[0] < config.min_inliers:
            break
        c = inl.mean(axis=0)
        _, _, vt = np.linalg.svd(inl - c, full_matrices=False)
        nn = vt[2]
        if wall is not None:
            nn = nn - (nn @ wall) * wall
            nn /= max(float(np.linalg.norm(nn)), 1e-12)
        nn = nn if nn[1] < 0 else -nn
        hh = float(-nn @ c)
        if (not (config.min_camera_height_m <= hh <= config.max_camera_height_m)
                or nn @ normal < math.cos(math.radians(max_step_deg))
                or -nn[1] < math.cos(math.radians(config.max_tilt_deg))):
            break  # each round a small correction; the result a floor a robot's camera can see
        converged = float(nn @ normal) > math.cos(math.radians(0.01)) and abs(hh - height) < 1e-4
        normal, height = nn, hh
        if converged:
            break
    inl = pts[np.abs(pts @ normal + height) < tol]
    spread = percentile(inl[:, 2], 95) - percentile(inl[:, 2], 5) if inl.shape[0] else 0.0
    far = _far_wall(depth_m, intrinsics, wall_plane, config) if wall_plane is not None else None
    return FloorPlane(tuple(float(x) for x in normal), height, int(counts[best]), spread,
                      inl[::max(1, len(inl) // 500)], far)


def _far_wall(depth_m: np.ndarray, intr: CameraIntrinsics, wall: tuple[np.ndarray, float],
              config: FloorConfig) -> tuple[float, float, float, float] | None:
    """The wall plane as (normal away from the camera, offset) when it bounds the room: at most
    max_below_fraction of the readings lie more than below_margin_m behind it, as the floor has
    nothing below it (a cabinet front has the wall behind it; FloorConfig.far_wall)."""
    if not config.far_wall:
        return None
    normal, offset = wall
    if offset < 0:
        normal, offset = -normal, -offset
    step = max(1, config.wall_grid_step_px)
    h, w = depth_m.shape
    sub = depth_m[::step, ::step]
    vv, uu = np.mgrid[0:h:step, 0:w:step]
    ok = sub > 0
    if not ok.any():
        return None
    behind = intr.backproject(uu[ok], vv[ok], sub[ok]) @ normal - offset
    if float((behind > config.below_margin_m).mean()) > config.max_below_fraction:
        return None
    return (*(float(x) for x in normal), float(offset))


def _wall_plane(depth_m: np.ndarray, intr: CameraIntrinsics, config: FloorConfig) -> tuple[np.ndarray, float] | None:
    """The largest vertical plane in view (a wall, a cabinet front) as (unit normal, offset:
    normal . p on it), or None when no plane is large enough to pin the vertical (FloorConfig.wall_reference)."""
    h, w = depth_m.shape
    step = max(1, config.wall_grid_step_px)
    sub = depth_m[::step, ::step]
    vv, uu = np.mgrid[0:h:step, 0:w:step]
    # (within the range where the depth is a measurement: the Kinect's readings pile up at its
    # range limit, a constant-depth 'plane' facing the camera whatever the surface's tilt)
    ok = (sub > 0) & (sub < config.wall_max_depth_m)
    m = int(ok.sum())
    need = config.wall_min_fraction * sub.size  # a share of the whole view, not of the readings
    if m < max(50, need):
        return None
    pts = intr.backproject(uu[ok], vv[ok], sub[ok]).astype(np.float64)
    rng = np.random.default_rng(config.seed + 1)
    # local triples: a random point and two more within wall_neighbourhood_px in the image
    # (three points of one surface far more often than three anywhere): grid offsets drawn at
    # random, kept where both land on a reading
    index = np.full(sub.shape, -1, np.intp)
    index[ok] = np.arange(m)
    rows, cols = np.nonzero(ok)
    i0 = rng.integers(0, m, size=config.wall_iterations)
    r = max(1, config.wall_neighbourhood_px // step)
    off = rng.integers(-r, r + 1, size=(config.wall_iterations, 2, 2))
    rr = np.clip(rows[i0, None] + off[:, :, 0], 0, sub.shape[0] - 1)
    cc = np.clip(cols[i0, None] + off[:, :, 1], 0, sub.shape[1] - 1)
    j = index[rr, cc]
    use = (j >= 0).all(axis=1) & (j[:, 0] != j[:, 1]) & (j[:, 0] != i0) & (j[:, 1] != i0)
    if not use.any():
        return None
    trip = np.column_stack([i0[use], j[use]])
    a, b, c = pts[trip[:, 0]], pts[trip[:, 1]], pts[trip[:, 2]]
    n = np.cross(b - a, c - a)
    norm = np.linalg.norm(n, axis=1)
    keep = norm > 1e-9
    n, a = n[keep] / norm[keep, None], a[keep]
    # vertical planes only: the normal within max_tilt_deg of the camera's horizontal plane
    vertical = np.abs(n[:, 1]) <= math.sin(math.radians(config.max_tilt_deg))
    if not vertical.any():
        return None
    n, a = n[vertical], a[vertical]
    fg_cfg = ForegroundConfig()
    tol = config.inlier_tol_m + kinect_disparity_step_m(pts[:, 2], fg_cfg)
    resid = np.abs(pts @ n.T - np.einsum("ij,ij->i", n, a)[None, :])
    counts = (resid < tol[:, None]).sum(axis=0)
    best = int(np.argmax(counts))
    if counts[best] < need:
        return None
    normal = n[best]
    offset = float(n[best] @ a[best])
    grid = np.zeros(sub.shape, np.uint8)

    def connected_inliers(normal: np.ndarray, offset: float) -> np.ndarray:
        # the largest 8-connected patch of inliers on the grid: one surface, not several
        # objects that happen to stand at one depth (a constant-depth 'plane' through them)
        grid[:] = 0
        grid[ok] = np.abs(pts @ normal - offset) < tol
        k, lab, stats, _ = cv2.connectedComponentsWithStats(grid, connectivity=8)
        if k <= 1:
            return pts[:0]
        big = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        return pts[lab[ok] == big]

    for _ in range(4):  # least squares on the inliers, re-selected
        inl = connected_inliers(normal, offset)
        if inl.shape[0] < 3:
            return None
        cen = inl.mean(axis=0)
        normal = np.linalg.svd(inl - cen, full_matrices=False)[2][2]
        offset = float(normal @ cen)
    if abs(normal[1]) > math.sin(math.radians(config.max_tilt_deg)):
        return None
    inl = connected_inliers(normal, offset)
    if inl.shape[0] < need:
        return None
    # extent along the wall: horizontally (perpendicular to the normal and camera y) and vertically
    horiz = np.cross(normal, [0.0, 1.0, 0.0])
    horiz /= max(float(np.linalg.norm(horiz)), 1e-12)
    vert = np.cross(horiz, normal)
    span_h = percentile(inl @ horiz, 98) - percentile(inl @ horiz, 2)
    span_v = percentile(inl @ vert, 98) - percentile(inl @ vert, 2)
    if span_h < config.wall_min_width_m or span_v < config.wall_min_height_m:
        return None
    scale = float(np.linalg.norm(normal))
    return normal / scale, offset / scale


@dataclass(frozen=True, eq=False)
class FloorTrack:
    """The floor plane carried from frame to frame (track_floor): the last fit and when it was made."""

    fit: "FloorPlane | FloorFailure | None" = None  # None: nothing fitted yet
    t_fit_s: float = -math.inf
    shape: tuple[int, int] = (0, 0)
    intrinsics: CameraIntrinsics | None = None
    n_fits: int = 0  # fits made so far (how often the cached plane was refused or expired)

    @property
    def plane(self) -> "FloorPlane | None":
        return self.fit if isinstance(self.fit, FloorPlane) else None


def track_floor(track: FloorTrack, frame: RGBDFrame, *, config: FloorConfig) -> FloorTrack:
    """The floor for this frame: the previous fit while it still holds, else a new fit.

    The robot's Kinect does not move against the floor while a session runs (it is bolted to
    the robot, which stands still facing the person), so refitting the plane every frame
    (RANSAC, ~3 ms) only re-draws sensor noise. The previous plane is kept while (a) it is
    younger than config.refit_after_s of source time and (b) it still explains the depth where
    it was seen: at least config.recheck_min_fraction of its supporting pixels that have a
    reading now lie within inlier_tol_m of it. A moved or re-pitched camera sees the floor at
    other depths at those pixels (a 1 deg pitch change moves a floor point 4 m out by ~7 cm
    off the plane), so the plane is refitted in that same frame; a person standing on part of
    the supporting floor leaves the rest to vouch for it. A failed fit is retried on the same
    schedule. The frame size or intrinsics changing, or the clock going backwards (a
    recording restarted), also refit.
    """
    depth, intr = frame.depth_m, frame.intrinsics
    fresh = (track.fit is not None and track.shape == depth.shape and track.intrinsics == intr
             and 0.0 <= frame.t_s - track.t_fit_s < config.refit_after_s)
    if fresh and (track.plane is None or _plane_still_fits(track.plane, depth, intr, config)):
        return track
    fit = fit_floor_plane(depth, intr, config=config)
    return FloorTrack(fit, float(frame.t_s), depth.shape, intr, track.n_fits + 1)


def _plane_still_fits(plane: FloorPlane, depth_m: np.ndarray, intr: CameraIntrinsics, config: FloorConfig) -> bool:
    """Does this frame's depth at the plane's own supporting pixels still lie on it?"""
    sup = plane.support_cam_m
    if sup is None or not len(sup):
        return True  # nothing to check against (a plane given from elsewhere): keep until it expires
    u, v = plane.support_pixels(depth_m.shape, intr)
    d = depth_m[v, u].astype(np.float64)
    seen = d > 0
    if int(seen.sum()) < max(3, config.min_inliers // 2):
        return False  # the floor's pixels lost their readings: look again
    pts = intr.backproject(u[seen], v[seen], d[seen])
    on = np.abs(pts @ np.asarray(plane.up_cam) + plane.camera_height_m) < config.inlier_tol_m
    return float(on.mean()) >= config.recheck_min_fraction


def _rays(shape: tuple[int, int], intr: CameraIntrinsics, ds: int) -> tuple[np.ndarray, np.ndarray]:
    h, w = shape
    u = (np.arange(0, w * ds, ds, dtype=np.float32) - intr.cx) / intr.fx
    v = (np.arange(0, h * ds, ds, dtype=np.float32) - intr.cy) / intr.fy
    return u[None, :], v[:, None]
