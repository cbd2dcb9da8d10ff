"""Vectorised ray casting of scaled capsules (ellipsoids are the zero-length case) over image boxes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinect_io.frames import CameraIntrinsics


@dataclass(frozen=True, eq=False)
class Primitive:
    """A scaled capsule in the camera frame.

    The solid is {p : dist(S^-1 R^T (p - center), segment z in [-h, h]) <= 1} with
    S = diag(scale): an elliptic cylinder of half-axes (sx, sy) and half-length h*sz along the
    local z axis, closed by half-ellipsoid caps of height sz. h = 0 gives an ellipsoid.

    Attributes:
        center_m: (3,) camera frame.  R: (3, 3) R_cam_local.  scale_m: (3,) (sx, sy, sz).
        half_len: h, in units of sz.  label: PartLabel value.  owner: person index.
        mat_lo / mat_hi / split_m: material below / above local z = split_m (metres, the
            local axis), e.g. a sleeve ending part-way down an arm.
    """

    center_m: np.ndarray
    R: np.ndarray
    scale_m: np.ndarray
    half_len: float
    label: int
    mat_lo: int
    mat_hi: int = -1
    split_m: float = -1e9
    owner: int = 0

    @property
    def bound_radius_m(self) -> float:
        return float(np.max(self.scale_m) + self.half_len * self.scale_m[2])

    def contains(self, points_m: np.ndarray, margin_m: float = 0.0) -> np.ndarray:
        """(N, 3) camera-frame points -> bool inside (shrunk by margin_m, roughly)."""
        q = (np.asarray(points_m) - self.center_m) @ self.R / self.scale_m
        z = np.clip(q[:, 2], -self.half_len, self.half_len)
        d = np.sqrt(q[:, 0] ** 2 + q[:, 1] ** 2 + (q[:, 2] - z) ** 2)
        return d <= 1.0 - margin_m / float(np.min(self.scale_m))

    def volume_m3(self) -> float:
        sx, sy, sz = self.scale_m
        return float(sx * sy * sz * (4.0 / 3.0 * np.pi + 2.0 * self.half_len * np.pi))


@dataclass(frozen=True, eq=False)
class RayHits:
    """Nearest hits inside an image box (v0:v1, u0:u1).

    depth_m: (h, w) float32 z (inf = no hit); label / material: uint8 (255 = none);
    owner: uint8 person index; normal_cam: (h, w, 3) float32 unit normals (0 where no hit).
    """

    v0: int
    u0: int
    depth_m: np.ndarray
    label: np.ndarray
    material: np.ndarray
    owner: np.ndarray
    normal_cam: np.ndarray

    @property
    def box(self) -> tuple[int, int, int, int]:
        h, w = self.depth_m.shape
        return self.v0, self.v0 + h, self.u0, self.u0 + w


_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def _project_box(p: Primitive, intr: CameraIntrinsics) -> tuple[int, int, int, int] | None:
    """Image box (v0, v1, u0, u1) of the primitive's oriented bounding box, clipped."""
    ext = np.array([p.scale_m[0], p.scale_m[1], p.scale_m[2] * (1.0 + p.half_len)])
    pts = (p.center_m + (_CORNERS * ext) @ p.R.T).tolist()
    # Eight corners: plain float arithmetic (the same IEEE double operations as numpy's, in
    # the same order, without a dozen tiny array calls).
    if max(q[2] for q in pts) < 0.05:
        return None
    fx, fy, cx, cy = intr.fx, intr.fy, intr.cx, intr.cy
    us = [cx + fx * x / max(z, 0.05) for x, _, z in pts]
    vs = [cy + fy * y / max(z, 0.05) for _, y, z in pts]
    u0, u1 = int(min(us)), int(max(us)) + 2
    v0, v1 = int(min(vs)), int(max(vs)) + 2
    u0, v0 = max(u0, 0), max(v0, 0)
    u1, v1 = min(u1, intr.width), min(v1, intr.height)
    if u1 <= u0 or v1 <= v0:
        return None
    return v0, v1, u0, u1


def primitives_box(prims: list[Primitive], intr: CameraIntrinsics, boxes=None) -> tuple[int, int, int, int] | None:
    """Union of the primitives' projected image boxes (v0, v1, u0, u1), or None if none is visible."""
    boxes = [b for b in (boxes or [_project_box(p, intr) for p in prims]) if b is not None]
    if not boxes:
        return None
    return (min(b[0] for b in boxes), max(b[1] for b in boxes),
            min(b[2] for b in boxes), max(b[3] for b in boxes))


def _ray_frame(p: Primitive, xn: np.ndarray, yn: np.ndarray):
    """The rays in the primitive's unit frame: (bb, a0, a1, a2, h) -- the centre and the ray
    directions mapped by S^-1 R^T, and the half length (float32 throughout)."""
    M = (p.R / p.scale_m[None, :]).T.astype(np.float32)  # S^-1 R^T
    bb = (M @ p.center_m.astype(np.float32)).astype(np.float32)
    a0 = M[0, 0] * xn + M[0, 1] * yn + M[0, 2]
    a1 = M[1, 0] * xn + M[1, 1] * yn + M[1, 2]
    a2 = M[2, 0] * xn + M[2, 1] * yn + M[2, 2]
    h = np.float32(p.half_len)
    return bb, a0, a1, a2, h


def _intersect(p: Primitive, xn: np.ndarray, yn: np.ndarray):
    """Dense ray-primitive intersection over a box: (t, a0, a1, a2, bb, zc); t = inf on a miss."""
    bb, a0, a1, a2, h = _ray_frame(p, xn, yn)
    A2 = a0 * a0 + a1 * a1
    B = a0 * bb[0] + a1 * bb[1]
    C = bb[0] ** 2 + bb[1] ** 2 - 1.0
    with np.errstate(invalid="ignore", divide="ignore"):
        if h > 0:
            disc = B * B - A2 * C
            tc = (B - np.sqrt(disc)) / A2   # NaN where the infinite cylinder is missed
            zl = tc * a2 - bb[2]
            # nearest cap centre for rays that hit the cylinder outside the straight part
            s = np.clip(zl, -h, h)
            s = np.where(np.isnan(s), 0, s).astype(np.float32)
        else:
            s = np.float32(0.0)
        b2 = bb[2] + s
        A3 = A2 + a2 * a2
        B3 = B + a2 * b2
        C3 = C + b2 * b2
        disc3 = B3 * B3 - A3 * C3
        ts = (B3 - np.sqrt(disc3)) / A3
        if h > 0:
            cyl = np.abs(zl) <= h
            t = np.where(cyl, tc, ts)
            zc = np.where(cyl, zl, s)
        else:
            t, zc = ts, s
        t = np.where(t > 0, t, np.inf)  # NaN compares False -> inf
    return t.astype(np.float32), a0, a1, a2, bb, zc


def _depth_only(p: Primitive, xn: np.ndarray, yn: np.ndarray) -> np.ndarray:
    """_intersect's t alone (the first pass needs nothing else): the same float32 operations
    in the same order, without the outputs it would drop and without copies (bit-identical)."""
    bb, a0, a1, a2, h = _ray_frame(p, xn, yn)
    A2 = a0 * a0
    A2 += a1 * a1
    B = a0 * bb[0]
    B += a1 * bb[1]
    C = bb[0] ** 2 + bb[1] ** 2 - 1.0
    with np.errstate(invalid="ignore", divide="ignore"):
        if h > 0:
            disc = B * B
            disc -= A2 * C
            np.sqrt(disc, out=disc)
            tc = B - disc
            tc /= A2                 # NaN where the infinite cylinder is missed
            zl = tc * a2
            zl -= bb[2]
            s = np.clip(zl, -h, h)
            s[np.isnan(s)] = 0
            b2 = bb[2] + s
        else:
            b2 = bb[2] + np.float32(0.0)
        A3 = A2 + a2 * a2
        B3 = a2 * b2
        B3 += B                      # B + a2 * b2 (addition commutes exactly)
        C3 = b2 * b2
        C3 += C                      # C + b2 * b2
        disc3 = B3 * B3
        disc3 -= A3 * C3
        np.sqrt(disc3, out=disc3)
        ts = B3 - disc3
        ts /= A3
        if h > 0:
            t = np.where(np.abs(zl) <= h, tc, ts)
        else:
            t = ts
        t[~(t > 0)] = np.inf         # NaN compares False -> inf
    return t


def pixel_grid(prims: list[Primitive], intr: CameraIntrinsics):
    """The pixels the rays go through: (each primitive's image box or None, their union box
    (v0, v1, u0, u1), the union box's normalised x = (u - cx) / fx and y = (v - cy) / fy as
    float32 rows), or None if no primitive is in view."""
    boxes = [_project_box(p, intr) for p in prims]
    box = primitives_box(prims, intr, boxes)
    if box is None:
        return None
    V0, V1, U0, U1 = box
    xn_all = (np.arange(U0, U1, dtype=np.float32) - intr.cx) / intr.fx
    yn_all = (np.arange(V0, V1, dtype=np.float32) - intr.cy) / intr.fy
    return boxes, box, xn_all, yn_all


def raycast(prims: list[Primitive], intr: CameraIntrinsics) -> RayHits | None:
    """Cast one ray per pixel through the primitives' union box; nearest hit wins.

    Rays start at the camera centre with direction (xn, yn, 1), so the ray parameter t is the
    depth z directly. Each primitive is tested only inside the image box of its oriented
    bounding box, with dense array arithmetic (no per-pixel indexing in the hot loop).
    """
    grid = pixel_grid(prims, intr)
    if grid is None:
        return None
    boxes, (V0, V1, U0, U1), xn_all, yn_all = grid
    H, W = V1 - V0, U1 - U0
    depth = np.full((H, W), np.inf, np.float32)
    winner = np.full((H, W), -1, np.int16)
    for i, (p, b) in enumerate(zip(prims, boxes)):
        if b is None:
            continue
        v0, v1, u0, u1 = b
        xn = xn_all[u0 - U0:u1 - U0][None, :]
        yn = yn_all[v0 - V0:v1 - V0][:, None]
        t = _depth_only(p, xn, yn)
        sub_d = depth[v0 - V0:v1 - V0, u0 - U0:u1 - U0]
        win = t < sub_d
        np.copyto(sub_d, t, where=win)
        np.copyto(winner[v0 - V0:v1 - V0, u0 - U0:u1 - U0], np.int16(i), where=win)
    label, material, owner, normal = _surface(prims, depth, winner, xn_all, yn_all)
    return RayHits(V0, U0, depth, label, material, owner, normal)


def _surface(prims: list[Primitive], depth: np.ndarray, winner: np.ndarray, xn_all: np.ndarray,
             yn_all: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Labels, materials, owners and unit normals of the winning primitives' hits.

    Bit-identical to evaluating each primitive's expressions on its own gathered pixels: the
    hits are grouped by primitive with a stable sort (each group stays in image order), each
    primitive's coefficients are repeated over its group, and the same float32 (float64 for
    the material split) element-wise operations run on all hits at once. Only the 3x3
    rotation of the normals is a per-primitive matmul, on exactly the rows it had before.
    """
    H, W = depth.shape
    flat_win = winner.reshape(-1)
    # label / owner per primitive, looked up by winner (-1, no hit, takes the last entry: 255)
    label = np.array([p.label for p in prims] + [255], np.uint8)[flat_win]
    owner = np.array([p.owner for p in prims] + [255], np.uint8)[flat_win]
    material = np.full(H * W, 255, np.uint8)
    normal = np.zeros((H * W, 3), np.float32)
    hit = np.flatnonzero(flat_win >= 0)
    if hit.size:
        win = flat_win[hit]
        order = np.argsort(win, kind="stable")
        idx = hit[order]            # grouped by primitive, each group in image order
        counts = np.bincount(win, minlength=len(prims))
        bounds = np.concatenate(([0], np.cumsum(counts)))
        t = depth.reshape(-1)[idx]
        rows, cols = np.divmod(idx, W)
        x, y = xn_all[cols], yn_all[rows]
        n_p = len(prims)
        coef = np.empty((n_p, 18), np.float32)  # M (9, row-major), bb (3), 1/scale (3), h, -h
        big = np.empty((n_p, 2), np.float64)    # scale_z, split_m
        codes = np.empty((n_p, 4), np.int64)    # label, owner, mat_lo, mat_hi
        for i, p in enumerate(prims):
            if counts[i] == 0:
                continue
            M = (p.R / p.scale_m[None, :]).T.astype(np.float32)
            coef[i, 0:9] = M.reshape(-1)
            coef[i, 9:12] = (M @ p.center_m.astype(np.float32)).astype(np.float32)
            coef[i, 12:15] = p.scale_m.astype(np.float32)
            coef[i, 15], coef[i, 16] = -p.half_len, p.half_len
            big[i] = p.scale_m[2], p.split_m
            codes[i] = p.label, p.owner, p.mat_lo, p.mat_hi
        c = np.repeat(coef.T, counts, axis=1)        # (18, n): row k = coefficient k per hit
        q0 = t * (c[0] * x + c[1] * y + c[2]) - c[9]
        q1 = t * (c[3] * x + c[4] * y + c[5]) - c[10]
        q2 = t * (c[6] * x + c[7] * y + c[8]) - c[11]
        cd = np.repeat(codes.T, counts, axis=1)
        bg = np.repeat(big.T, counts, axis=1)
        material[idx] = np.where((cd[3] >= 0) & (q2 * bg[0] >= bg[1]), cd[3], cd[2])
        # normal = R S^-1 (hit - nearest axis point), the gradient of the scaled distance
        zc = np.minimum(np.maximum(q2, c[15]), c[16])   # = np.clip (finite values)
        nl = np.empty((idx.size, 3), np.float32)
        np.divide(q0, c[12], out=nl[:, 0])
        np.divide(q2 - zc, c[14], out=nl[:, 2])
        np.divide(q1, c[13], out=nl[:, 1])
        nrm = np.empty_like(nl)
        for i, p in enumerate(prims):
            s, e = bounds[i], bounds[i + 1]
            if e > s:
                nrm[s:e] = nl[s:e] @ p.R.T.astype(np.float32)
        # unit length: the sum of squares in np.linalg.norm's order ((x2 + y2) + z2), all at once
        n0, n1, n2 = nrm[:, 0], nrm[:, 1], nrm[:, 2]
        nrm /= (np.sqrt((n0 * n0 + n1 * n1) + n2 * n2) + 1e-12)[:, None]
        px = np.dtype((np.void, 12))  # one normal as 12 raw bytes: a single-item scatter
        normal.view(px).reshape(-1)[idx] = nrm.view(px).reshape(-1)
    return (label.reshape(H, W), material.reshape(H, W), owner.reshape(H, W), normal.reshape(H, W, 3))
