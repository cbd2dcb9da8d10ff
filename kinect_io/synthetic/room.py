"""The lab room and the robot's camera: walls, floor, furniture at several depths, rendered once."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from kinect_io.frames import CameraIntrinsics
from kinect_io.synthetic.kinematics import rot
from kinect_io.synthetic.raycast import Primitive


@dataclass(frozen=True, eq=False)
class Camera:
    """The robot's Kinect: position (world, metres), pitch (+ = looking up) and roll, degrees."""

    height_m: float = 1.2
    pitch_deg: float = 3.0
    roll_deg: float = 0.0
    intrinsics: CameraIntrinsics = CameraIntrinsics()

    @property
    def position_m(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.height_m])

    @cached_property
    def R_world_cam(self) -> np.ndarray:
        # Level camera: x_cam = X, y_cam = -Z (down), z_cam = Y (forward).
        R0 = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
        return rot([0, 1.0, 0], self.roll_deg) @ rot([1.0, 0, 0], self.pitch_deg) @ R0

    @cached_property
    def R_cam_world(self) -> np.ndarray:
        return self.R_world_cam.T

    @property
    def up_cam(self) -> np.ndarray:
        """Gravity "up" expressed in the camera frame."""
        return self.R_cam_world @ np.array([0.0, 0.0, 1.0])

    def to_cam(self, p_world: np.ndarray) -> np.ndarray:
        return (np.asarray(p_world) - self.position_m) @ self.R_world_cam

    def prim_to_cam(self, p: Primitive) -> Primitive:
        return Primitive(self.to_cam(p.center_m), self.R_cam_world @ p.R, p.scale_m, p.half_len,
                         p.label, p.mat_lo, p.mat_hi, p.split_m, p.owner)

    def top_elevation_deg(self) -> float:
        """Elevation above horizontal of the image's top edge (centre column)."""
        return self.pitch_deg + np.degrees(np.arctan(self.intrinsics.cy / self.intrinsics.fy))


@dataclass(frozen=True, eq=False)
class Box:
    """Axis-aligned furniture box (world): min/max corners, RGB albedo 0-1."""

    lo: np.ndarray
    hi: np.ndarray
    rgb: np.ndarray


@dataclass(frozen=True, eq=False)
class Room:
    """Floor Z=0, ceiling, back wall at Y=back_m, side walls at X=+-half_width_m, furniture."""

    back_m: float
    half_width_m: float
    ceiling_m: float
    wall_rgb: np.ndarray
    floor_rgb: np.ndarray
    boxes: tuple[Box, ...]
    posters: tuple[tuple[float, float, float, float, np.ndarray], ...]  # (x0,x1,z0,z1,rgb) on back wall
    light_m: np.ndarray  # ceiling light, world


def make_room(rng: np.random.Generator) -> Room:
    """A lab-like room: a back wall mostly 3.8-5.5 m away, desks, cabinets, a shelf, a chair."""
    back = float(rng.uniform(3.4, 5.0))
    hw = float(rng.uniform(2.0, 3.0))
    wall = np.array(rng.choice([[0.86, 0.85, 0.80], [0.80, 0.82, 0.84], [0.88, 0.84, 0.74],
                                [0.75, 0.78, 0.72]])) * rng.uniform(0.9, 1.05)
    floor = np.array(rng.choice([[0.55, 0.52, 0.48], [0.45, 0.45, 0.47], [0.62, 0.55, 0.42]]))
    boxes = []
    wood = np.array([0.62, 0.45, 0.30]) * rng.uniform(0.85, 1.1)   # skin-like on purpose
    grey = np.array([0.55, 0.57, 0.60]) * rng.uniform(0.8, 1.1)
    # Desk along the back wall (at a random side), cabinet, bookshelf, a chair-ish box nearer.
    side = rng.choice([-1.0, 1.0])
    x0 = side * rng.uniform(0.3, 1.2)
    boxes.append(Box(np.array([min(x0, x0 + side * 1.6), back - 0.8, 0.70]),
                     np.array([max(x0, x0 + side * 1.6), back - 0.05, 0.75]), wood))
    for lx in (x0 + side * 0.05, x0 + side * 1.5):  # desk legs
        boxes.append(Box(np.array([lx - 0.03, back - 0.75, 0.0]), np.array([lx + 0.03, back - 0.1, 0.70]), grey))
    cab_x = -side * rng.uniform(0.8, 1.6)
    boxes.append(Box(np.array([cab_x - 0.45, back - 0.5, 0.0]), np.array([cab_x + 0.45, back - 0.02, 1.9]),
                     grey * rng.uniform(0.7, 1.0)))
    shelf_y = rng.uniform(1.8, back - 1.0)
    boxes.append(Box(np.array([side * hw - 0.4 * side - 0.2, shelf_y, 0.0]),
                     np.array([side * hw - 0.4 * side + 0.2, shelf_y + 0.9, 1.6]),
                     np.array([0.35, 0.25, 0.18]) * rng.uniform(0.8, 1.2)))
    chair_x = -side * rng.uniform(1.1, 1.8)
    chair_y = rng.uniform(1.4, 3.0)
    boxes.append(Box(np.array([chair_x - 0.25, chair_y - 0.25, 0.42]), np.array([chair_x + 0.25, chair_y + 0.25, 0.5]),
                     np.array([0.15, 0.15, 0.18])))
    boxes.append(Box(np.array([chair_x - 0.25, chair_y + 0.2, 0.5]), np.array([chair_x + 0.25, chair_y + 0.27, 0.95]),
                     np.array([0.15, 0.15, 0.18])))
    boxes.append(Box(np.array([chair_x - 0.04, chair_y - 0.04, 0.0]), np.array([chair_x + 0.04, chair_y + 0.04, 0.42]),
                     np.array([0.2, 0.2, 0.2])))
    # A monitor on the desk and a bag on the floor by the cabinet (small things at other depths).
    mx = x0 + side * rng.uniform(0.4, 1.1)
    boxes.append(Box(np.array([mx - 0.27, back - 0.45, 0.75]), np.array([mx + 0.27, back - 0.40, 1.12]),
                     np.array([0.08, 0.08, 0.09])))
    boxes.append(Box(np.array([mx - 0.05, back - 0.45, 0.75]), np.array([mx + 0.05, back - 0.35, 0.80]),
                     np.array([0.12, 0.12, 0.12])))
    bx = cab_x + rng.uniform(-0.3, 0.3)
    boxes.append(Box(np.array([bx - 0.18, back - 0.95, 0.0]), np.array([bx + 0.18, back - 0.7, 0.42]),
                     rng.choice([[0.15, 0.2, 0.35], [0.45, 0.12, 0.1], [0.2, 0.2, 0.2]])))
    posters = []
    for _ in range(int(rng.integers(1, 4))):
        px = rng.uniform(-hw + 0.3, hw - 1.0)
        pz = rng.uniform(1.2, 1.6)
        posters.append((px, px + rng.uniform(0.4, 0.9), pz, pz + rng.uniform(0.5, 0.8),
                        rng.uniform(0.1, 0.95, 3)))
    light = np.array([rng.uniform(-0.5, 0.5), rng.uniform(0.5, 1.5), 2.6])
    return Room(back, hw, float(rng.uniform(2.6, 3.0)), wall, floor, tuple(boxes), tuple(posters), light)


def render_room(room: Room, cam: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Full-frame (true depth z (H, W) float32, shaded RGB (H, W, 3) float32 0-1) of the room."""
    intr = cam.intrinsics
    u = (np.arange(intr.width) - intr.cx) / intr.fx
    v = (np.arange(intr.height) - intr.cy) / intr.fy
    d_cam = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.ones((1, 1))), axis=-1)  # z = 1
    d_w = d_cam @ cam.R_world_cam.T  # world direction per pixel (scaled so that t = z)
    C = cam.position_m
    Hh, Ww = intr.height, intr.width
    best = np.full((Hh, Ww), np.inf)
    albedo = np.zeros((Hh, Ww, 3))
    normal = np.zeros((Hh, Ww, 3))

    def take(t, alb, n):
        m = (t > 1e-3) & (t < best)
        best[m] = t[m]
        albedo[m] = alb[m] if np.ndim(alb) == 3 else alb
        normal[m] = n

    with np.errstate(divide="ignore", invalid="ignore"):
        # planes: (axis, value, normal)
        for axis, val, n in ((2, 0.0, [0, 0, 1.0]), (2, room.ceiling_m, [0, 0, -1.0]),
                             (1, room.back_m, [0, -1.0, 0]), (0, -room.half_width_m, [1.0, 0, 0]),
                             (0, room.half_width_m, [-1.0, 0, 0])):
            t = (val - C[axis]) / d_w[..., axis]
            P = C + t[..., None] * d_w
            if axis == 2 and val == 0.0:  # floor tiles 0.5 m with slight per-tile variation
                ti = np.floor(P[..., 0] / 0.5).astype(int) * 31 + np.floor(P[..., 1] / 0.5).astype(int) * 17
                var = 0.93 + 0.07 * ((ti * 2654435761) % 1000 / 1000.0)
                alb = room.floor_rgb[None, None, :] * var[..., None]
            elif axis == 2:
                alb = np.ones((Hh, Ww, 3)) * 0.92
                m = (np.abs(P[..., 0] - room.light_m[0]) < 0.6) & (np.abs(P[..., 1] - room.light_m[1]) < 0.3)
                alb[m] = 1.6  # the ceiling light panel itself
            else:
                alb = np.ones((Hh, Ww, 3)) * room.wall_rgb
                if axis == 0:  # a door on each side wall
                    m = (P[..., 1] > 1.2) & (P[..., 1] < 2.1) & (P[..., 2] < 2.05)
                    alb[m] = np.array([0.45, 0.33, 0.22])
                if axis == 1:
                    for x0, x1, z0, z1, rgb in room.posters:
                        m = (P[..., 0] > x0) & (P[..., 0] < x1) & (P[..., 2] > z0) & (P[..., 2] < z1)
                        alb[m] = rgb
            take(t, alb, np.asarray(n))
        for box in room.boxes:
            # Only the box's projected image rectangle is tested (all furniture is in front).
            corners = np.array([[x, y, z] for x in (box.lo[0], box.hi[0]) for y in (box.lo[1], box.hi[1])
                                for z in (box.lo[2], box.hi[2])])
            pc = cam.to_cam(corners)
            if np.any(pc[:, 2] < 0.1):
                v0, v1, u0, u1 = 0, Hh, 0, Ww
            else:
                us = intr.cx + intr.fx * pc[:, 0] / pc[:, 2]
                vs = intr.cy + intr.fy * pc[:, 1] / pc[:, 2]
                u0, u1 = max(int(us.min()) - 1, 0), min(int(us.max()) + 2, Ww)
                v0, v1 = max(int(vs.min()) - 1, 0), min(int(vs.max()) + 2, Hh)
                if u1 <= u0 or v1 <= v0:
                    continue
            dw = d_w[v0:v1, u0:u1]
            t0 = (box.lo - C) / dw
            t1 = (box.hi - C) / dw
            tmin = np.minimum(t0, t1)
            tn = np.max(tmin, axis=-1)
            tf = np.min(np.maximum(t0, t1), axis=-1)
            sub = best[v0:v1, u0:u1]
            m = (tn < tf) & (tn > 1e-3) & (tn < sub)
            if not m.any():
                continue
            face = np.argmax(tmin, axis=-1)
            n = np.zeros(dw.shape)
            for k in range(3):
                n[..., k] = np.where(face == k, -np.sign(dw[..., k]), 0.0)
            sub[m] = tn[m]
            albedo[v0:v1, u0:u1][m] = box.rgb
            normal[v0:v1, u0:u1][m] = n[m]
    P = C + best[..., None] * d_w
    to_l = room.light_m - P
    dist = np.linalg.norm(to_l, axis=-1, keepdims=True)
    lam = np.clip(np.sum(normal * to_l / dist, axis=-1), 0, 1)
    shade = 0.55 + 0.55 * lam / (1.0 + 0.05 * dist[..., 0] ** 2)
    # Low-frequency wall/floor dirt and exposure fall-off towards the corners (vignetting).
    yy, xx = np.mgrid[0:Hh, 0:Ww]
    vig = 1.0 - 0.18 * (((xx - intr.cx) / intr.width) ** 2 + ((yy - intr.cy) / intr.height) ** 2) * 2.0
    rgb = albedo * shade[..., None] * vig[..., None]
    # t is z because every ray direction has z_cam = 1.
    return best.astype(np.float32), rgb.astype(np.float32)
