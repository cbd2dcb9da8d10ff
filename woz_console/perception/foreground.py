"""Paper II-C, step 1: depth-based person extraction (floor removal, depth-edge components, person test)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics, RGBDFrame
from woz_console.perception.segmentation_config import (DEFAULT_SEGMENTATION_CONFIG, FloorConfig,
                                                        ForegroundConfig, SegmentationConfig)
from woz_console.perception.types import Box, Foreground


@dataclass(frozen=True)
class FloorPlane:
    """A fitted floor: unit up vector in camera coordinates and the camera's height above it.

    Height of a camera-frame point p above the floor = up_cam . p + camera_height_m.
    """

    up_cam: tuple[float, float, float]
    camera_height_m: float
    n_inliers: int

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (*self.up_cam, self.camera_height_m)


@dataclass(frozen=True)
class FloorFailure:
    reason: str

    def __bool__(self) -> bool:
        return False


def kinect_edge_threshold_m(z_m: np.ndarray, cfg: ForegroundConfig) -> np.ndarray:
    """Largest depth step between neighbours on one surface (see ForegroundConfig.edge_sigmas)."""
    sigma = 0.0012 + 0.0019 * (z_m - 0.4) ** 2
    step = z_m * z_m / (8.0 * cfg.ir_focal_px * cfg.baseline_m)
    return np.maximum(cfg.edge_min_m, cfg.edge_sigmas * (sigma + step))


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
    idx = rng.integers(0, m, size=(config.iterations, 3))
    p0, p1, p2 = pts[idx[:, 0]], pts[idx[:, 1]], pts[idx[:, 2]]
    n = np.cross(p1 - p0, p2 - p0)
    norm = np.linalg.norm(n, axis=1)
    good = norm > 1e-9
    n[good] /= norm[good, None]
    n[n[:, 1] > 0] *= -1.0  # point up, i.e. towards camera -y
    cos_tilt = -n[:, 1]
    d = -np.einsum("ij,ij->i", n, p0)  # camera height above the plane
    good &= cos_tilt >= math.cos(math.radians(config.max_tilt_deg))
    good &= (d >= config.min_camera_height_m) & (d <= config.max_camera_height_m)
    if not good.any():
        return FloorFailure("no horizontal plane below the camera in the lowest rows")
    n, d = n[good], d[good]
    resid = np.abs(pts @ n.T + d[None, :])
    counts = (resid < config.inlier_tol_m).sum(axis=0)
    best = int(np.argmax(counts))
    if counts[best] < config.min_inliers:
        return FloorFailure(f"floor plane has only {int(counts[best])} supporting points")
    inl = pts[resid[:, best] < config.inlier_tol_m]
    # Least-squares refinement of the best hypothesis on its inliers.
    c = inl.mean(axis=0)
    _, _, vt = np.linalg.svd(inl - c, full_matrices=False)
    normal = vt[2]
    if normal[1] > 0:
        normal = -normal
    height = float(-normal @ c)
    if not (config.min_camera_height_m <= height <= config.max_camera_height_m):
        normal, height = n[best], float(d[best])
    return FloorPlane(tuple(float(x) for x in normal), height, int(inl.shape[0]))


def _rays(shape: tuple[int, int], intr: CameraIntrinsics, ds: int) -> tuple[np.ndarray, np.ndarray]:
    h, w = shape
    u = (np.arange(0, w * ds, ds, dtype=np.float32) - intr.cx) / intr.fx
    v = (np.arange(0, h * ds, ds, dtype=np.float32) - intr.cy) / intr.fy
    return u[None, :], v[:, None]


def _edge_free(z: np.ndarray, valid: np.ndarray, cfg: ForegroundConfig) -> np.ndarray:
    """valid pixels none of whose 4-neighbours is across a depth edge."""
    thr = kinect_edge_threshold_m(z, cfg)
    out = valid.copy()
    dx = np.abs(np.diff(z, axis=1))
    ex = (dx > np.minimum(thr[:, 1:], thr[:, :-1])) & valid[:, 1:] & valid[:, :-1]
    out[:, 1:] &= ~ex
    out[:, :-1] &= ~ex
    dy = np.abs(np.diff(z, axis=0))
    ey = (dy > np.minimum(thr[1:, :], thr[:-1, :])) & valid[1:, :] & valid[:-1, :]
    out[1:, :] &= ~ey
    out[:-1, :] &= ~ey
    return out


@dataclass(frozen=True)
class _Component:
    label: int
    n_px: int
    depth_m: float
    x0: int
    y0: int
    w: int
    h: int


def _looks_like_person(comp: _Component, labels: np.ndarray, cfg: ForegroundConfig,
                       fx: float, fy: float, ds: int, image_h: int) -> tuple[bool, str]:
    z = comp.depth_m
    area = comp.n_px * (ds * z) ** 2 / (fx * fy)
    width = comp.w * ds * z / fx
    height = comp.h * ds * z / fy
    fov_h = image_h * z / fy
    min_h = min(cfg.person_min_height_m, cfg.person_min_height_fov_fraction * fov_h)
    if area < cfg.person_min_area_m2:
        return False, f"area {area:.2f} m^2"
    if not (cfg.person_min_width_m <= width <= cfg.person_max_width_m):
        return False, f"width {width:.2f} m"
    if not (min_h <= height <= cfg.person_max_height_m):
        return False, f"height {height:.2f} m"
    if comp.y0 > 1:  # top inside the image: a head must sit on shoulders
        crop = labels[comp.y0:comp.y0 + comp.h, comp.x0:comp.x0 + comp.w] == comp.label
        px_per_m = fy / (ds * z)
        r_head = max(1, int(cfg.head_probe_m * px_per_m))
        r_s0, r_s1 = int(0.25 * px_per_m), max(int(0.25 * px_per_m) + 1, int(0.55 * px_per_m))
        if r_s1 <= crop.shape[0]:
            cols = np.nonzero(crop[:r_head].any(axis=0))[0]
            head_w = (cols.max() - cols.min() + 1) if cols.size else 0
            cols = np.nonzero(crop[r_s0:r_s1].any(axis=0))[0]
            shoulder_w = (cols.max() - cols.min() + 1) if cols.size else 0
            if shoulder_w == 0 or head_w > cfg.head_to_shoulder_max * shoulder_w:
                return False, "no head on shoulders"
    return True, ""


def extract_foreground(frame: RGBDFrame, *, config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG,
                       background: np.ndarray | None = None,
                       floor: FloorPlane | None = None) -> Foreground:
    """Paper II-C: the nearest large connected depth component that looks like a person.

    Args:
        frame: the RGB-D frame.
        config: thresholds (SegmentationConfig.foreground / .floor).
        background: optional (H, W) float32 empty-scene depth in metres (0 = unknown); pixels
            not clearly in front of it are background.
        floor: a known floor plane (else one is fitted in this frame; fitting failing is fine).
    Returns:
        Foreground. found is False with a reason for nobody / several people; then ``mask``
        holds every person-like component (so skin can still be inspected) or nothing.
    """
    cfg = config.foreground
    intr = frame.intrinsics
    ds = max(1, cfg.downsample)
    depth = frame.depth_m
    H, W = depth.shape
    if floor is None:
        fitted = fit_floor_plane(depth, intr, config=config.floor)
        floor = fitted if isinstance(fitted, FloorPlane) else None
    z = np.ascontiguousarray(depth[::ds, ::ds])
    valid = (z > cfg.min_depth_m) & (z < cfg.max_depth_m)
    if background is not None:
        bg = background[::ds, ::ds]
        valid &= ~((bg > 0) & (z >= bg - cfg.background_tol_m))
    if floor is not None:
        ru, rv = _rays(z.shape, intr, ds)
        n = floor.up_cam
        height = z * (n[0] * ru + n[1] * rv + n[2]) + floor.camera_height_m
        valid &= height > cfg.floor_tol_m
    free = _edge_free(z, valid, cfg)
    n_lab, labels, stats, _ = cv2.connectedComponentsWithStats(free.astype(np.uint8), connectivity=4)
    counts = stats[:, cv2.CC_STAT_AREA].astype(np.float64)
    zsum = np.bincount(labels.ravel(), weights=np.where(free, z, 0).ravel(), minlength=n_lab)
    floor_t = floor.as_tuple() if floor is not None else None
    comps = []
    min_px = 0.01 * intr.fx * intr.fy / (ds * ds * cfg.max_depth_m ** 2)  # 0.01 m^2 at max range
    for k in range(1, n_lab):
        if counts[k] < max(8, min_px):
            continue
        s = stats[k]
        comps.append(_Component(k, int(counts[k]), float(zsum[k] / counts[k]), int(s[0]), int(s[1]),
                                int(s[2]), int(s[3])))
    people = []
    for c in comps:
        ok, _ = _looks_like_person(c, labels, cfg, intr.fx, intr.fy, ds, H)
        if ok:
            people.append(c)
    if not people:
        # A person split by a depth edge (e.g. forearms across the waist): try the union of
        # each large component with its depth-compatible neighbours once.
        for c in sorted(comps, key=lambda c: -c.n_px)[:6]:
            members = _attached(c, comps, labels, cfg, ds, intr)
            merged = _union_component(c, members, labels)
            ok, _ = _looks_like_person(merged[0], merged[1], cfg, intr.fx, intr.fy, ds, H)
            if ok:
                people.append(c)
                break
    if not people:
        return Foreground(np.zeros((H, W), bool), False, "nobody in range (no person-sized depth component)",
                          0.0, 0, floor_t, ())
    people.sort(key=lambda c: c.depth_m)
    taken: set[int] = set()
    person_labels = {p.label for p in people}
    crops = []
    for c in people:
        members = [m for m in _attached(c, comps, labels, cfg, ds, intr) if m.label not in taken]
        labs = [c.label] + [m.label for m in members if m.label not in person_labels]
        taken.update(labs)
        crops.append(_refine_full(labels, labs, depth, z, ds, cfg, floor, intr))
    full = np.zeros((H, W), bool)
    boxes, depths = [], []
    for keep, (fy0, fx0) in crops:
        sub = full[fy0:fy0 + keep.shape[0], fx0:fx0 + keep.shape[1]]
        sub |= keep
        x, y, w, h = cv2.boundingRect(keep.astype(np.uint8))
        boxes.append(Box(fx0 + x, fy0 + y, fx0 + x + w, fy0 + y + h))
        d = depth[fy0:fy0 + keep.shape[0], fx0:fx0 + keep.shape[1]][keep]
        d = d[d > 0]
        depths.append(float(np.median(d)) if d.size else 0.0)
    order = np.argsort(depths)
    boxes = tuple(boxes[i] for i in order)
    depths = [depths[i] for i in order]
    if len(people) > 1:
        return Foreground(full, False,
                          f"{len(people)} people in range (nearest at {depths[0]:.2f} m): no single person facing the robot",
                          depths[0], len(people), floor_t, boxes)
    return Foreground(full, True, "", depths[0], 1, floor_t, boxes)


def _attached(seed: _Component, comps: list[_Component], labels: np.ndarray, cfg: ForegroundConfig,
              ds: int, intr: CameraIntrinsics) -> list[_Component]:
    """Components touching the seed (within merge_gap_px) at a depth an arm could be at."""
    g = cfg.merge_gap_px
    y0, y1 = max(0, seed.y0 - g), min(labels.shape[0], seed.y0 + seed.h + g)
    x0, x1 = max(0, seed.x0 - g), min(labels.shape[1], seed.x0 + seed.w + g)
    crop = labels[y0:y1, x0:x1]
    grown = cv2.dilate((crop == seed.label).astype(np.uint8), np.ones((2 * g + 1, 2 * g + 1), np.uint8))
    near = set(np.unique(crop[grown > 0]).tolist()) - {0, seed.label}
    out = []
    for c in comps:
        if c.label in near and seed.depth_m - cfg.merge_front_m <= c.depth_m <= seed.depth_m + cfg.merge_behind_m:
            area = c.n_px * (ds * c.depth_m) ** 2 / (intr.fx * intr.fy)
            if area < 0.5:  # not a wall or a table
                out.append(c)
    return out


def _union_component(seed: _Component, members: list[_Component], labels: np.ndarray) -> tuple[_Component, np.ndarray]:
    labs = [seed.label] + [m.label for m in members]
    mask = np.isin(labels, labs)
    ys, xs = np.nonzero(mask)
    n = int(mask.sum())
    zmean = (seed.depth_m * seed.n_px + sum(m.depth_m * m.n_px for m in members)) / max(1, n)
    lab = np.where(mask, seed.label, 0).astype(labels.dtype)
    return _Component(seed.label, n, zmean, int(xs.min()), int(ys.min()),
                      int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)), lab


def _refine_full(labels: np.ndarray, labs: list[int], depth: np.ndarray, z_ds: np.ndarray, ds: int,
                 cfg: ForegroundConfig, floor: FloorPlane | None,
                 intr: CameraIntrinsics) -> tuple[np.ndarray, tuple[int, int]]:
    """Upsample a downsampled component mask; keep full-res pixels at the component's depth.

    Returns the full-resolution mask of the component's bounding box and the box's (y0, x0).
    """
    H, W = depth.shape
    sel = np.isin(labels, labs)
    x, y, w, h = cv2.boundingRect(sel.astype(np.uint8))
    y0, y1 = max(0, y - 1), min(labels.shape[0], y + h + 1)
    x0, x1 = max(0, x - 1), min(labels.shape[1], x + w + 1)
    msk = sel[y0:y1, x0:x1]
    if ds == 1:
        return msk.copy(), (y0, x0)
    sub = cv2.dilate(msk.astype(np.uint8), np.ones((3, 3), np.uint8))
    # Each grown pixel takes the depth of its neighbouring component pixel (max filter on a
    # mask-only depth: neighbours on one body surface differ by less than the edge step).
    zref = cv2.dilate(np.where(msk, z_ds[y0:y1, x0:x1], 0).astype(np.float32), np.ones((3, 3), np.uint8))
    up = cv2.resize(sub, None, fx=ds, fy=ds, interpolation=cv2.INTER_NEAREST)
    zup = cv2.resize(zref, None, fx=ds, fy=ds, interpolation=cv2.INTER_NEAREST)
    fy0, fx0 = y0 * ds, x0 * ds
    fy1, fx1 = min(H, fy0 + up.shape[0]), min(W, fx0 + up.shape[1])
    up, zup = up[:fy1 - fy0, :fx1 - fx0], zup[:fy1 - fy0, :fx1 - fx0]
    d = depth[fy0:fy1, fx0:fx1]
    thr = kinect_edge_threshold_m(zup, cfg) * 1.5
    keep = (up > 0) & (d > 0) & (np.abs(d - zup) < thr)
    if floor is not None:  # the floor next to the feet is at the feet's depth: cut by height
        n = floor.up_cam
        ru = ((np.arange(fx0, fx1, dtype=np.float32) - intr.cx) / intr.fx)[None, :]
        rv = ((np.arange(fy0, fy1, dtype=np.float32) - intr.cy) / intr.fy)[:, None]
        keep &= d * (n[0] * ru + n[1] * rv + n[2]) + floor.camera_height_m > cfg.floor_tol_m
    # Pixels with no reading inside the person (hair, dark cloth) stay the person's when
    # enclosed by it: a 3x3 closing, applied to the no-reading pixels only.
    closed = cv2.morphologyEx(keep.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8)) > 0
    keep |= closed & (d == 0)
    return keep, (fy0, fx0)
