"""The fast ray caster is bit-identical to its plain formulation (dense _intersect per primitive,
each primitive's winning pixels gathered and shaded on their own), on real bodies and odd shapes."""

from __future__ import annotations

import numpy as np

from kinect_io.synthetic import open_synthetic
from kinect_io.synthetic.kinematics import build_body
from kinect_io.synthetic.raycast import Primitive, _intersect, pixel_grid, raycast


def _plain_raycast(prims, intr):
    """The ray caster as it was before the speed work (the reference for bit identity)."""
    # (the pixel grid is shared with raycast: the speed work changed the per-primitive loop
    # and the shading, which this reference keeps in their plain form)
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
        t = _intersect(p, xn_all[u0 - U0:u1 - U0][None, :], yn_all[v0 - V0:v1 - V0][:, None])[0]
        sub_d = depth[v0 - V0:v1 - V0, u0 - U0:u1 - U0]
        win = t < sub_d
        np.copyto(sub_d, t, where=win)
        np.copyto(winner[v0 - V0:v1 - V0, u0 - U0:u1 - U0], np.int16(i), where=win)
    label = np.full((H, W), 255, np.uint8)
    material = np.full((H, W), 255, np.uint8)
    owner = np.full((H, W), 255, np.uint8)
    normal = np.zeros((H, W, 3), np.float32)
    fl, fm, fo, fn, ft = label.reshape(-1), material.reshape(-1), owner.reshape(-1), normal.reshape(-1, 3), depth.reshape(-1)
    for i, (p, b) in enumerate(zip(prims, boxes)):
        if b is None:
            continue
        v0, v1, u0, u1 = b
        rr, cc = np.nonzero(winner[v0 - V0:v1 - V0, u0 - U0:u1 - U0] == i)
        if rr.size == 0:
            continue
        rr += v0 - V0
        cc += u0 - U0
        idx = rr * W + cc
        t, x, y = ft[idx], xn_all[cc], yn_all[rr]
        M = (p.R / p.scale_m[None, :]).T.astype(np.float32)
        bb = (M @ p.center_m.astype(np.float32)).astype(np.float32)
        q0 = t * (M[0, 0] * x + M[0, 1] * y + M[0, 2]) - bb[0]
        q1 = t * (M[1, 0] * x + M[1, 1] * y + M[1, 2]) - bb[1]
        q2 = t * (M[2, 0] * x + M[2, 1] * y + M[2, 2]) - bb[2]
        fl[idx], fo[idx] = p.label, p.owner
        fm[idx] = np.where(q2 * p.scale_m[2] >= p.split_m, p.mat_hi, p.mat_lo) if p.mat_hi >= 0 else p.mat_lo
        zc = np.clip(q2, -p.half_len, p.half_len)
        n = (np.stack([q0, q1, q2 - zc], axis=1) / p.scale_m.astype(np.float32)) @ p.R.T.astype(np.float32)
        n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-12
        fn[idx] = n
    return (V0, U0), depth, label, material, owner, normal


def _assert_identical(prims, intr):
    fast = raycast(prims, intr)
    plain = _plain_raycast(prims, intr)
    assert (fast is None) == (plain is None)
    if fast is None:
        return 0
    (v0, u0), *arrays = plain
    assert (fast.v0, fast.u0) == (v0, u0)
    for name, a in zip(("depth_m", "label", "material", "owner", "normal_cam"), arrays):
        b = getattr(fast, name)
        assert b.dtype == a.dtype and b.shape == a.shape, name
        assert a.tobytes() == b.tobytes(), name
    return int(np.isfinite(fast.depth_m).sum())


def test_bodies_in_transition_cast_bit_identically():
    src = open_synthetic("two_people?seed=5", realtime=False)
    r = src.renderer
    cam = r.scenario.camera
    hit_px = 0
    for i in (0, 45, 130, 175, 260):  # walking, holds and transitions, one and two people
        states = r.scenario.states_at(i / r.scenario.fps)
        prims = [cam.prim_to_cam(p) for st in states
                 for p in build_body(st.person, st.pose, st.placement, owner=st.owner).primitives]
        hit_px += _assert_identical(prims, r.intr)
    assert hit_px > 10_000


def test_odd_primitives_cast_bit_identically():
    # Tilted capsules and ellipsoids, overlapping, partly off-screen, one behind the camera,
    # one with a material split: every branch of the intersection and surface passes.
    intr = open_synthetic("study", realtime=False).renderer.intr
    rng = np.random.default_rng(3)
    prims = []
    for k in range(14):
        q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        c = np.array([rng.uniform(-1.4, 1.4), rng.uniform(-1.0, 1.0), rng.uniform(0.8, 3.0)])
        half = float(rng.uniform(0.5, 4.0)) if k % 2 else 0.0
        prims.append(Primitive(c, q, rng.uniform(0.03, 0.25, 3), half, k + 1, k % 7,
                               mat_hi=(k + 3) % 7 if k % 3 == 0 else -1, split_m=float(rng.uniform(-0.1, 0.1)),
                               owner=k % 2))
    prims.append(Primitive(np.array([0.0, 0.0, -1.0]), np.eye(3), np.full(3, 0.1), 1.0, 20, 1))
    assert _assert_identical(prims, intr) > 1000
    assert _assert_identical(prims[-1:], intr) == 0  # nothing in front of the camera


def test_pixel_view_copy_equals_the_broadcast_masked_copy():
    from kinect_io.synthetic.scene import _pixels
    rng = np.random.default_rng(4)
    dst = rng.random((30, 40, 3)).astype(np.float32)
    src = rng.random((20, 25, 3)).astype(np.float32)
    src[0, 0] = np.nan  # raw bytes move as they are
    mask = rng.random((20, 25)) < 0.5
    plain, fast = dst.copy(), dst.copy()
    np.copyto(plain[5:25, 10:35], src, where=mask[..., None])
    np.copyto(_pixels(fast)[5:25, 10:35], _pixels(src), where=mask)
    assert plain.tobytes() == fast.tobytes()
