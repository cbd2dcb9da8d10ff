"""Constructed RGB-D test frames for the segmentation tests: a person drawn from boxes/ellipses with labels.

Not a renderer: flat parts at known depths, so each segmentation step can be checked
against exactly known pixels. Heights follow Drillis & Contini ratios (anthropometry.py).
"""

from __future__ import annotations

import cv2
import numpy as np

from kinect_io.body import PartLabel
from kinect_io.frames import KINECT_V1_INTRINSICS, RGBDFrame

SKIN_RGB = (224, 172, 140)  # YCrCb ~ (186, 148, 108): inside Chai & Ngan
SKIN_DARK_RGB = (141, 85, 60)  # darker skin, still inside the range
SHIRT_RGB = (40, 90, 160)
TROUSERS_RGB = (40, 40, 50)
HAIR_RGB = (40, 30, 25)
FLOOR_RGB = (200, 170, 130)  # beige: inside the skin range on purpose (the floor must not pass)
WALL_RGB = (190, 190, 185)


class Scene:
    """Paint-order drawing of parts at depths; the nearest paint wins (z-buffer)."""

    def __init__(self, cam_height_m: float = 1.2, pitch_deg: float = 0.0, h: int = 480, w: int = 640):
        self.intr = KINECT_V1_INTRINSICS
        self.cam_h = cam_height_m
        self.pitch = np.radians(pitch_deg)
        self.rgb = np.zeros((h, w, 3), np.uint8)
        self.depth = np.zeros((h, w), np.float32)
        self.labels = np.zeros((h, w), np.uint8)
        self.zbuf = np.full((h, w), np.inf, np.float32)

    def project(self, lateral_m: float, height_m: float, dist_m: float) -> tuple[float, float]:
        """World point (x right, height above floor, distance ahead) -> pixel (u, v), camera pitched down."""
        y = -(height_m - self.cam_h)
        z = dist_m
        c, s = np.cos(self.pitch), np.sin(self.pitch)
        yc, zc = c * y - s * z, s * y + c * z
        return (self.intr.cx + lateral_m * self.intr.fx / zc, self.intr.cy + yc * self.intr.fy / zc)

    def _paint(self, mask: np.ndarray, z: float | np.ndarray, rgb, label: int, world: bool = True) -> None:
        zz = np.broadcast_to(np.asarray(z, np.float32), mask.shape)
        if world and self.pitch != 0.0:
            # z is the distance ahead (world); the camera pitched down sees it at camera depth
            # z / (cos p - r sin p) along the row's ray r = (v - cy) / fy.
            r = ((np.arange(mask.shape[0], dtype=np.float32) - self.intr.cy) / self.intr.fy)[:, None]
            zz = zz / (np.cos(self.pitch) - r * np.sin(self.pitch)).astype(np.float32)
        win = mask & (zz < self.zbuf)
        self.zbuf[win] = zz[win]
        self.depth[win] = zz[win]
        self.rgb[win] = rgb
        self.labels[win] = label

    def room(self, wall_m: float = 4.5) -> None:
        """Floor (world-down = cam_h) up to a wall wall_m ahead; the camera is pitched down by pitch."""
        h, w = self.depth.shape
        r = ((np.arange(h, dtype=np.float64) - self.intr.cy) / self.intr.fy)[:, None] * np.ones((1, w))
        c, s = np.cos(self.pitch), np.sin(self.pitch)
        den = r * c + s
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(den > 1e-6, self.cam_h / den, np.inf)  # camera z of the floor point
        forward = t * (c - r * s)
        floor = np.isfinite(t) & (forward < wall_m)
        self._paint(floor, np.where(floor, t, 0).astype(np.float32), FLOOR_RGB, PartLabel.BACKGROUND, world=False)
        wall_z = (wall_m / np.maximum(c - r * s, 1e-6)).astype(np.float32)
        self._paint(~floor, wall_z, WALL_RGB, PartLabel.BACKGROUND, world=False)

    def _rounded(self, m: np.ndarray, dist: float, round_m: float) -> np.ndarray:
        """Depth of a part bulging towards the camera by round_m across its width (a cylinder)."""
        if round_m <= 0 or not m.any():
            return np.float32(dist)
        xs = np.nonzero(m.any(axis=0))[0]
        c, half = 0.5 * (xs[0] + xs[-1]), max(1.0, 0.5 * (xs[-1] - xs[0] + 1))
        u = np.clip((np.arange(m.shape[1]) - c) / half, -1, 1)
        return (dist - round_m * np.sqrt(1 - u * u))[None, :].astype(np.float32) * np.ones((m.shape[0], 1), np.float32)

    def rect(self, lat0, lat1, h0, h1, dist, rgb, label, round_m: float = 0.0) -> None:
        p0 = self.project(lat0, h1, dist)
        p1 = self.project(lat1, h0, dist)
        m = np.zeros(self.depth.shape, np.uint8)
        cv2.rectangle(m, (int(round(p0[0])), int(round(p0[1]))), (int(round(p1[0])), int(round(p1[1]))), 1, -1)
        self._paint(m > 0, self._rounded(m > 0, dist, round_m), rgb, label)

    def segment(self, a, b, width_m, dist, rgb, label) -> None:
        """A thick line between world points a=(lat, height), b=(lat, height) at one distance."""
        pa, pb = self.project(a[0], a[1], dist), self.project(b[0], b[1], dist)
        m = np.zeros(self.depth.shape, np.uint8)
        t = max(1, int(round(width_m * self.intr.fx / dist)))
        cv2.line(m, (int(round(pa[0])), int(round(pa[1]))), (int(round(pb[0])), int(round(pb[1]))), 1, thickness=t)
        self._paint(m > 0, dist, rgb, label)

    def ellipse(self, lat, height, rx_m, ry_m, dist, rgb, label, round_m: float = 0.0) -> None:
        c = self.project(lat, height, dist)
        m = np.zeros(self.depth.shape, np.uint8)
        ax = (max(1, int(round(rx_m * self.intr.fx / dist))), max(1, int(round(ry_m * self.intr.fy / dist))))
        cv2.ellipse(m, (int(round(c[0])), int(round(c[1]))), ax, 0, 0, 360, 1, -1)
        self._paint(m > 0, self._rounded(m > 0, dist, round_m), rgb, label)

    def frame(self, t_s: float = 0.0, index: int = 0, noise_m: float = 0.0, seed: int = 0) -> RGBDFrame:
        depth = self.depth.copy()
        depth[~np.isfinite(depth)] = 0
        if noise_m > 0:
            rng = np.random.default_rng(seed)
            depth = np.where(depth > 0, depth + rng.normal(0, noise_m, depth.shape) * depth ** 2, 0).astype(np.float32)
        depth[(depth < 0.5) | (depth > 4.0)] = 0  # Kinect v1 range: no reading
        return RGBDFrame(self.rgb.copy(), depth.astype(np.float32), t_s, index, self.intr)


def forearm_line(stature_m: float = 1.75, lateral_m: float = 0.0, side: str = "left") -> tuple[float, float]:
    """Where person() draws a forearm with arms="sides": (its centre line's lateral x, its hand's
    tip height), metres -- beside the upper trunk's half-breadth (0.10 H) by 0.55 of the sleeve's
    half-width (0.045 H); the tip is the elbow (0.630 H) less forearm + hand (0.146 + 0.108 H).
    The drawn skin ends 0.02 H above the tip."""
    H = stature_m
    s = 1 if side == "left" else -1  # person's left = image right (+lateral)
    return lateral_m + s * (0.10 * H + 0.045 * H * 0.55), 0.630 * H - (0.146 + 0.108) * H


def person(scene: Scene, *, dist_m: float = 2.0, stature_m: float = 1.75, lateral_m: float = 0.0,
           arms: str = "sides", skin=SKIN_RGB) -> None:
    """Draw a frontal person; arms: "sides" | "crossed" | "hand_on_head" | "behind" | "none"."""
    H = stature_m
    X = lateral_m
    d = dist_m
    L = PartLabel
    hip, waist, sho, elbow = 0.530 * H, 0.610 * H, 0.818 * H, 0.630 * H
    _, tip = forearm_line(H, X)
    # legs
    for s in (-1, 1):
        scene.rect(X + s * 0.015 * H, X + s * 0.09 * H, 0.0, hip, d, TROUSERS_RGB, L.LOWER_BODY, round_m=0.06)
    scene.rect(X - 0.095 * H, X + 0.095 * H, hip, waist, d - 0.02, TROUSERS_RGB, L.LOWER_TRUNK, round_m=0.10)
    scene.rect(X - 0.10 * H, X + 0.10 * H, waist, sho, d - 0.03, SHIRT_RGB, L.UPPER_TRUNK, round_m=0.10)
    # neck + face (skin) and hair cap
    # neck above the collar (0.83 H) to the chin, face 0.14 x 0.20 m at H = 1.75, hair on top
    scene.rect(X - 0.03 * H, X + 0.03 * H, 0.83 * H, 0.88 * H, d - 0.02, skin, L.HEAD)
    scene.rect(X - 0.03 * H, X + 0.03 * H, sho - 0.01, 0.83 * H, d - 0.025, SHIRT_RGB, L.UPPER_TRUNK)  # collar
    scene.ellipse(X, 0.930 * H, 0.040 * H, 0.058 * H, d - 0.04, skin, L.HEAD, round_m=0.07)
    scene.ellipse(X, 0.975 * H, 0.046 * H, 0.028 * H, d - 0.035, HAIR_RGB, L.HEAD, round_m=0.06)
    ua = 0.045 * H  # upper-arm half-width of the drawn sleeve
    for side in ("left", "right"):
        s = 1 if side == "left" else -1  # person's left = image right (+lateral)
        ul = L.LEFT_UPPER_ARM if side == "left" else L.RIGHT_UPPER_ARM
        ll = L.LEFT_LOWER_ARM if side == "left" else L.RIGHT_LOWER_ARM
        xs, _ = forearm_line(H, X, side)  # (0.55 of the sleeve's half-width ua beside the trunk)
        if arms == "none":
            continue
        if arms == "behind":
            scene.rect(xs - ua * 0.5, xs + ua * 0.5, elbow, sho, d + 0.02, SHIRT_RGB, ul)
            continue
        if arms == "hand_on_head" and side == "right":
            # upper arm out to the side and up, forearm from the elbow to the top of the head
            el = (X - 0.25 * H, 0.86 * H)
            scene.segment((xs, sho), el, 0.05 * H, d - 0.01, SHIRT_RGB, ul)
            scene.segment(el, (X - 0.02 * H, 0.985 * H), 0.042 * H, d - 0.06, skin, ll)
            continue
        if arms == "hand_on_head" and side == "left":
            scene.rect(xs - ua * 0.5, xs + ua * 0.5, elbow, sho, d + 0.02, SHIRT_RGB, ul)  # other arm behind
            continue
        scene.rect(xs - ua * 0.5, xs + ua * 0.5, elbow, sho, d - 0.01, SHIRT_RGB, ul)
        if arms == "sides":
            scene.segment((xs, elbow), (xs, tip + 0.02 * H), 0.042 * H, d - 0.01, skin, ll)
        elif arms == "crossed":
            # forearms across the chest, each from its own elbow up to the other arm
            h0 = 0.69 * H if side == "left" else 0.72 * H
            h1 = h0 + 0.02 * H
            scene.segment((xs, elbow + 0.01 * H), (X - s * 0.10 * H, h0), 0.045 * H, d - 0.12 - (0.02 if side == "left" else 0), skin, ll)
            _ = h1


def person_frame(*, dist_m: float = 2.0, stature_m: float = 1.75, arms: str = "sides", lateral_m: float = 0.0,
                 pitch_deg: float = 0.0, cam_height_m: float = 1.2, noise_m: float = 0.0, t_s: float = 0.0,
                 skin=SKIN_RGB, extra_people: tuple[tuple[float, float], ...] = ()) -> tuple[RGBDFrame, np.ndarray]:
    """(frame, truth labels) of one constructed person (plus optional extra people at (lateral, dist))."""
    sc = Scene(cam_height_m=cam_height_m, pitch_deg=pitch_deg)
    sc.room()
    for lat, dist in extra_people:
        person(sc, dist_m=dist, stature_m=stature_m, lateral_m=lat, arms="sides", skin=skin)
    person(sc, dist_m=dist_m, stature_m=stature_m, lateral_m=lateral_m, arms=arms, skin=skin)
    fr = sc.frame(t_s=t_s, noise_m=noise_m)
    return fr, sc.labels.copy()
