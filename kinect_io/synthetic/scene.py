"""Renders a scenario's frames: cached room background + the people's box, Kinect depth, truth."""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from kinect_io.body import Ellipsoid, GroundTruth
from kinect_io.frames import RGBDFrame
from kinect_io.synthetic.kinect_depth import (DEFAULT_KINECT, KinectDepthConfig, SensorPrep, prepare_sensor,
                                              sensor_depth, sensor_depth_prepared)
from kinect_io.synthetic.kinematics import (EYE, HAIR, LIPS, SHIRT, SHOES, SKIN, TROUSERS, Body,
                                            build_body, sway_transform)
from kinect_io.synthetic.raycast import RayHits, raycast
from kinect_io.synthetic.room import render_room
from kinect_io.synthetic.timeline import ActorState, Scenario
from kinect_io.synthetic.truth import LazyEllipsoids, nisa_truth, part_ellipsoids


@dataclass(frozen=True)
class RenderConfig:
    """Colour-camera look: lighting, image noise, softness (values chosen by eye against the
    real PCL frame in shared/data/real: soft, slightly noisy, no hard aliasing)."""

    ambient: float = 0.58
    diffuse: float = 0.50
    colour_noise_sigma: float = 3.0      # 8-bit levels, per channel
    blur_sigma_px: float = 0.7           # optics + Bayer demosaicing softness
    texture_amplitude: float = 0.05      # low-frequency albedo variation of skin and cloth
    background_banks: int = 4            # pre-noised background frames cycled per frame
    body_cache: int = 6                  # body renders kept (held poses re-use them)
    # Colour-to-depth registration error (x, y) px: the colour image is shifted by it against
    # depth and the labels (which follow the geometry). A Kinect's factory registration is
    # off by ~1-2 px, more near the image borders (libfreenect registration; Herrera et al.
    # 2012, "Joint depth and color camera calibration"). 0 = perfect registration.
    colour_offset_px: tuple[int, int] = (0, 0)


DEFAULT_RENDER = RenderConfig()

_DARK_MATERIALS_LUMA = 0.18  # albedo luma below this absorbs IR: more dropouts


@dataclass(frozen=True, eq=False)
class BodyLayer:
    """One render of the people in their joint image box (cached while nothing moves)."""

    hits: RayHits
    rgb: np.ndarray       # (h, w, 3) float32 0-255 shaded, without noise
    dark: np.ndarray      # (h, w) bool IR-absorbing surfaces
    # The layer pasted into the room, before this frame's noise (_Pasted; built on first use).
    pasted: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class _Pasted:
    """A body layer composited into the (static) room: everything of _composite that does not
    depend on the frame's noise draws, kept with the layer so a held pose pays for it once.
    Speed only: frames are bit-identical to compositing from scratch."""

    region: tuple[int, int, int, int]  # R0, R1, C0, C1: the re-simulated part of the image
    sensor: SensorPrep                 # the true depth there (room + body), prepared
    dark: np.ndarray                   # (h, w) bool visible IR-absorbing pixels
    colour_blurred: np.ndarray         # (h, w, 3) float32 clean room + body, softened
    labels: np.ndarray                 # (v1-v0, u1-u0) uint8 subject labels in the body box


class SceneRenderer:
    """Turns a Scenario into RGBDFrames with GroundTruth, deterministically per (seed, index)."""

    def __init__(self, scenario: Scenario, *, render: RenderConfig = DEFAULT_RENDER,
                 kinect: KinectDepthConfig = DEFAULT_KINECT) -> None:
        self.scenario = scenario
        self.cfg = render
        self.kinect = kinect
        cam = scenario.camera
        self.intr = cam.intrinsics
        bg = _background(scenario, render, kinect)
        self.bg_z, self.bg_rgb, self.wb = bg["z"], bg["rgb"], bg["wb"]
        self._depth_noise, self._colour_noise = bg["depth_noise"], bg["colour_noise"]
        self._uniform, self._texture, self._pad, self._banks = bg["uniform"], bg["texture"], bg["pad"], bg["banks"]
        self._cache: OrderedDict = OrderedDict()
        self._truth_cache: OrderedDict = OrderedDict()
        self._light_cam = cam.to_cam(scenario.room.light_m)

    # --- body layer ------------------------------------------------------------------------
    def _albedos(self, states: list[ActorState]) -> dict[int, np.ndarray]:
        tables = {}
        for st in states:
            a = st.person.appearance
            t = np.zeros((8, 3), np.float32)
            t[SKIN], t[HAIR], t[SHIRT] = a.skin_rgb, a.hair_rgb, a.shirt_rgb
            t[TROUSERS], t[SHOES] = a.trousers_rgb, a.shoes_rgb
            t[EYE] = a.skin_rgb * 0.35
            t[LIPS] = a.skin_rgb * np.array([1.0, 0.78, 0.8])
            tables[st.owner] = t
        return tables

    def _body_layer(self, states: list[ActorState], get_bodies) -> BodyLayer | None:
        key = tuple(st.render_key for st in states)
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        cam = self.scenario.camera
        prims = [cam.prim_to_cam(p) for b in get_bodies() for p in b.primitives]
        hits = raycast(prims, self.intr)
        layer = None
        if hits is not None:
            layer = self._shade(states, hits)
        self._cache[key] = layer
        while len(self._cache) > self.cfg.body_cache:
            self._cache.popitem(last=False)
        return layer

    def _shade(self, states: list[ActorState], hits: RayHits) -> BodyLayer:
        """Lambertian shading of the hits under the room's ceiling light (dense over the box)."""
        h, w = hits.depth_m.shape
        v0, v1, u0, u1 = hits.box
        finite = np.isfinite(hits.depth_m)
        z = np.where(finite, hits.depth_m, 0).astype(np.float32, copy=False)
        xs = ((np.arange(u0, u1, dtype=np.float32) - self.intr.cx) / self.intr.fx)[None, :]
        ys = ((np.arange(v0, v1, dtype=np.float32) - self.intr.cy) / self.intr.fy)[:, None]
        lx, ly, lz = (float(c) for c in self._light_cam)
        Lx, Ly, Lz = lx - xs * z, ly - ys * z, lz - z
        inv = 1.0 / np.sqrt(Lx * Lx + Ly * Ly + Lz * Lz)
        nx, ny, nz = hits.normal_cam[..., 0], hits.normal_cam[..., 1], hits.normal_cam[..., 2]
        lam = np.clip((nx * Lx + ny * Ly + nz * Lz) * inv, 0, 1)
        # A soft fill from the camera side (lab ceiling bounce) keeps shadows from going black.
        fill = np.clip(-nz, 0, 1)
        shade = (self.cfg.ambient * (0.75 + 0.25 * fill) + self.cfg.diffuse * lam) * finite
        # Soften the shading across primitive junctions (bodies have no creases where two
        # capsules meet): normalised blur of the shade over ~2 cm on the body.
        zmed = float(z.sum() / max(int(finite.sum()), 1)) if finite.any() else 2.0  # mean depth
        k = int(max(1.0, 0.02 * self.intr.fx / zmed)) * 2 + 1
        mask = finite.astype(np.float32)
        num = cv2.stackBlur(shade.astype(np.float32, copy=False), (k, k))
        den = cv2.stackBlur(mask, (k, k))
        shade = (0.35 * shade + 0.65 * num / np.maximum(den, 1e-3)) * self._texture[v0:v1, u0:u1]
        # albedo lookup: (owner, material) -> RGB
        tables = self._albedos(states)
        n_own = max(tables) + 1
        lut = np.zeros((n_own * 8 + 1, 3), np.float32)
        for o, table in tables.items():
            lut[o * 8:(o + 1) * 8] = table
        code = np.where(finite, hits.owner.astype(np.int32) * 8 + np.minimum(hits.material, 7), n_own * 8)
        albedo = np.take(lut, code, axis=0)  # = lut[code], a faster gather
        luma = albedo @ np.array([0.299, 0.587, 0.114], np.float32)
        dark = finite & (luma < _DARK_MATERIALS_LUMA) & (hits.material != SKIN)
        rgb = albedo  # albedo * (shade * 255) * wb, in its buffer (the same products in order)
        rgb *= (shade * 255.0)[..., None]
        rgb *= self.wb
        return BodyLayer(hits, rgb.astype(np.float32, copy=False), dark)

    # --- ground truth ------------------------------------------------------------------------
    def _truth(self, st: ActorState, get_body, labels: np.ndarray, n_people: int) -> GroundTruth:
        cam = self.scenario.camera
        held = st.render_key[0] == "h"
        # Holds: the truth of the un-swayed pose, computed once; the sway is a rigid motion, so
        # the ellipsoids follow it exactly and the classes do not change (+-0.25 deg).
        key = st.render_key[:3] if held else st.render_key
        cached = self._truth_cache.get(key)
        if cached is None:
            tbody = (build_body(st.person, replace(st.pose, sway_deg=(0.0, 0.0)), st.placement)
                     if held else get_body())
            prims = [cam.prim_to_cam(p) for p in tbody.primitives if p.owner == st.owner]
            prims = [replace(p, owner=0) for p in prims]
            # transitions: computed on first access, with fewer samples (a new solid every frame)
            ell = part_ellipsoids(prims) if held else LazyEllipsoids(lambda: part_ellipsoids(prims, n_samples=250))
            cached = (ell,
                      nisa_truth(tbody, cam.position_m, st.person.shape.chest_half_depth_m),
                      tbody.joints["hip_centre"])
            self._truth_cache[key] = cached
            while len(self._truth_cache) > 16:
                self._truth_cache.popitem(last=False)
        ell, nt, hip = cached
        if held and st.pose.sway_deg != (0.0, 0.0):
            Rw, pivot = sway_transform(st.pose.sway_deg, st.placement)
            Rc = cam.R_cam_world @ Rw @ cam.R_world_cam
            pc = cam.to_cam(pivot)
            ell = {k: Ellipsoid(pc + Rc @ (e.center_m - pc), e.radii_m, Rc @ e.R) for k, e in ell.items()}
        dist = float(np.hypot(hip[0] - cam.position_m[0], hip[1] - cam.position_m[1]))
        return GroundTruth(
            labels=labels, ellipsoids=ell, upper_trunk=nt.upper_trunk, lower_trunk=nt.lower_trunk,
            lean=nt.lean, arm_left=nt.arm_left, arm_right=nt.arm_right, arms=nt.arms,
            level=nt.level, finer=nt.finer, upper_trunk_yaw_deg=nt.upper_trunk_yaw_deg,
            lower_trunk_yaw_deg=nt.lower_trunk_yaw_deg, held=st.held, hold_id=st.hold_id,
            pose_name=st.pose_name, arm_config=st.arm_config, distance_m=dist,
            extra={"lean_pitch_deg": nt.lean_pitch_deg, "lean_roll_deg": nt.lean_roll_deg,
                   "margins": nt.margins, "skin_tone_index": st.person.appearance.skin_tone_index,
                   "stature_m": st.person.shape.stature_m, "person_seed": st.person.seed,
                   "up_cam": cam.up_cam.tolist(), "camera_height_m": cam.height_m,
                   "camera_pitch_deg": cam.pitch_deg, "camera_roll_deg": cam.roll_deg,
                   "n_people": n_people})

    def _empty_truth(self, labels: np.ndarray, n_people: int) -> GroundTruth:
        cam = self.scenario.camera
        return GroundTruth(labels=labels, ellipsoids={}, upper_trunk="", lower_trunk="", lean="",
                           arm_left="", arm_right="", arms="", level="", finer=0,
                           upper_trunk_yaw_deg=float("nan"), lower_trunk_yaw_deg=float("nan"),
                           held=False, hold_id=None, pose_name="empty", arm_config="",
                           distance_m=float("nan"),
                           extra={"up_cam": cam.up_cam.tolist(), "n_people": n_people,
                                  "camera_height_m": cam.height_m, "camera_pitch_deg": cam.pitch_deg,
                                  "camera_roll_deg": cam.roll_deg})

    # --- one frame ---------------------------------------------------------------------------
    def render(self, index: int) -> RGBDFrame:
        """Frame ``index`` (t = index / fps): pure function of the scenario and the index."""
        sc = self.scenario
        t_s = index / sc.fps
        rng = np.random.default_rng([sc.seed, 1, index])
        states = sc.states_at(t_s)
        bodies: list[Body] = []

        def get_bodies() -> list[Body]:
            if not bodies:
                bodies.extend(build_body(st.person, st.pose, st.placement, owner=st.owner) for st in states)
            return bodies

        k = int(rng.integers(len(self._banks)))
        depth_bank, rgb_bank = self._banks[k]
        depth = depth_bank.copy()
        rgb = rgb_bank.copy()
        H, W = depth.shape
        labels = np.zeros((H, W), np.uint8)
        layer = self._body_layer(states, get_bodies) if states else None
        if layer is not None:
            self._composite(layer, rng, depth, rgb, labels)
        subject = [i for i, st in enumerate(states) if st.owner == 0]
        if subject:
            gt = self._truth(states[subject[0]], lambda: get_bodies()[subject[0]], labels, len(states))
        else:
            gt = self._empty_truth(labels, len(states))
        dx, dy = self.cfg.colour_offset_px
        if dx or dy:
            rgb = _shift_image(rgb, dx, dy)
        return RGBDFrame(rgb, depth, t_s, index, self.intr, gt)

    def _pasted(self, layer: BodyLayer) -> _Pasted:
        cached = layer.pasted.get("room")
        if cached is not None:
            return cached
        H, W = self.bg_z.shape
        hits = layer.hits
        v0, v1, u0, u1 = hits.box
        bz = hits.depth_m
        finite = np.isfinite(bz)
        zmin = float(np.min(bz[finite])) if finite.any() else 1.0
        shadow_px = int(np.ceil(self.kinect.projector_focal_px * self.kinect.projector_baseline_m
                                / max(zmin, 0.3))) + 3
        # Region to re-simulate: the body box, widened left for the projector shadow.
        R0, R1 = max(v0 - 2, 0), min(v1 + 2, H)
        C0, C1 = max(u0 - shadow_px, 0), min(u1 + 3, W)
        h, w = R1 - R0, C1 - C0
        inner = (slice(v0 - R0, v1 - R0), slice(u0 - C0, u1 - C0))
        zt = self.bg_z[R0:R1, C0:C1].copy()
        vis = np.zeros((h, w), bool)
        vis[inner] = bz < zt[inner]
        np.copyto(zt[inner], bz, where=vis[inner])
        dark = np.zeros((h, w), bool)
        dark[inner] = layer.dark & vis[inner]
        # Colour: clean background + body, softened (the frame adds fresh sensor noise).
        col = self.bg_rgb[R0:R1, C0:C1].copy()
        np.copyto(_pixels(col)[inner], _pixels(layer.rgb), where=vis[inner])
        col = cv2.GaussianBlur(col, (0, 0), self.cfg.blur_sigma_px)
        labels = np.where(vis[inner] & (hits.owner == 0), hits.label, 0).astype(np.uint8)
        for a in (zt, dark, col, labels):
            a.flags.writeable = False
        pasted = _Pasted((R0, R1, C0, C1), prepare_sensor(zt, cfg=self.kinect, fx_px=self.intr.fx), dark,
                         col, labels)
        layer.pasted["room"] = pasted
        return pasted

    def _composite(self, layer: BodyLayer, rng: np.random.Generator, depth: np.ndarray,
                   rgb: np.ndarray, labels: np.ndarray) -> None:
        """Paste the body layer into the frame and re-simulate the sensor around it."""
        pasted = self._pasted(layer)
        R0, R1, C0, C1 = pasted.region
        h, w = R1 - R0, C1 - C0
        oy, ox = (int(v) for v in rng.integers(0, self._pad, 2))
        sl = (slice(oy, oy + h), slice(ox, ox + w))
        d = sensor_depth_prepared(pasted.sensor, self._depth_noise[sl],
                                  (self._uniform[0][sl], self._uniform[1][sl]), dark=pasted.dark, cfg=self.kinect)
        d[:, :max(0, self.kinect.left_border_px - C0)] = 0.0
        depth[R0:R1, C0:C1] = d
        oy, ox = (int(v) for v in rng.integers(0, self._pad, 2))
        col = pasted.colour_blurred + self._colour_noise[oy:oy + h, ox:ox + w]
        # (clipped in its buffer; the assignment's float -> uint8 cast truncates like astype)
        rgb[R0:R1, C0:C1] = np.clip(col, 0, 255, out=col)
        v0, v1, u0, u1 = layer.hits.box
        labels[v0:v1, u0:u1] = pasted.labels

    def body_at(self, index: int) -> list[Body]:
        """The posed bodies (world frame) of frame ``index`` (for tests and tools)."""
        states = self.scenario.states_at(index / self.scenario.fps)
        return [build_body(st.person, st.pose, st.placement, owner=st.owner) for st in states]

    def true_depth(self, index: int) -> np.ndarray:
        """(H, W) float32 noise-free depth of frame ``index`` (room + people; inf = nothing)."""
        z = self.bg_z.copy()
        states = self.scenario.states_at(index / self.scenario.fps)
        if states:
            cam = self.scenario.camera
            prims = [cam.prim_to_cam(p) for st in states
                     for p in build_body(st.person, st.pose, st.placement, owner=st.owner).primitives]
            hits = raycast(prims, self.intr)
            if hits is not None:
                v0, v1, u0, u1 = hits.box
                np.minimum(z[v0:v1, u0:u1], hits.depth_m, out=z[v0:v1, u0:u1])
        return z


# Room renders and noise banks depend only on (seed, camera, room, configs): scenarios of the
# same seed share them (the console switching scenario, tests). Small, bounded, read-only.
_BACKGROUNDS: OrderedDict = OrderedDict()
_BACKGROUNDS_LOCK = threading.Lock()
_BACKGROUNDS_MAX = 3


def _pixels(img: np.ndarray) -> np.ndarray:
    """(h, w, c) C-contiguous image as an (h, w) view of c-channel pixels (raw bytes): a
    masked copy moves whole pixels at once instead of broadcasting the mask over channels."""
    assert img.flags.c_contiguous, "pixel view needs a C-contiguous image"
    return img.view(np.dtype((np.void, img.shape[-1] * img.itemsize)))[..., 0]


def _shift_image(img: np.ndarray, dx: int, dy: int) -> np.ndarray:
    """img moved by (dx, dy) px (right, down), the uncovered border filled from its edge."""
    H, W = img.shape[:2]
    m = np.float32([[1, 0, dx], [0, 1, dy]])
    return cv2.warpAffine(img, m, (W, H), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)


def _background(scenario: Scenario, render: RenderConfig, kinect: KinectDepthConfig) -> dict:
    cam, room = scenario.camera, scenario.room
    key = (scenario.seed, cam.height_m, cam.pitch_deg, cam.roll_deg, cam.intrinsics, room.back_m,
           room.half_width_m, room.ceiling_m, render, kinect)
    with _BACKGROUNDS_LOCK:
        if key in _BACKGROUNDS:
            _BACKGROUNDS.move_to_end(key)
            return _BACKGROUNDS[key]
    intr = cam.intrinsics
    rng = np.random.default_rng([scenario.seed, 7])
    bg_z, bg_rgb = render_room(room, cam)
    H, W = bg_z.shape
    # Colour-camera gain / white balance for this session.
    wb = rng.uniform([0.94, 0.96, 0.92], [1.06, 1.03, 1.08]).astype(np.float32)
    bg_rgb = cv2.GaussianBlur(np.clip(bg_rgb * 255.0 * wb, 0, 255), (0, 0), render.blur_sigma_px)
    # Noise fields, larger than the image, sliced at random offsets per frame.
    pad = 96
    white = rng.standard_normal((H + pad, W + pad), np.float32)
    smooth = cv2.GaussianBlur(rng.standard_normal((H + pad, W + pad), np.float32), (0, 0), 1.5) * 2.4
    c = kinect.noise_correlated_frac
    out = {
        "z": bg_z, "rgb": bg_rgb, "wb": wb, "pad": pad,
        "depth_noise": np.sqrt(1 - c * c) * white + c * smooth,
        "colour_noise": rng.standard_normal((H + pad, W + pad, 3), np.float32) * render.colour_noise_sigma,
        "uniform": rng.random((2, H + pad, W + pad), np.float32),
        "texture": 1.0 + render.texture_amplitude * cv2.GaussianBlur(
            rng.standard_normal((H, W), np.float32), (0, 0), 4.0) * 4.0,
        "banks": [],
    }
    for k in range(render.background_banks):
        brng = np.random.default_rng([scenario.seed, 11, k])
        depth = sensor_depth(bg_z, brng, cfg=kinect, fx_px=intr.fx)
        depth[:, :kinect.left_border_px] = 0.0
        noise = brng.standard_normal((H, W, 3), np.float32) * render.colour_noise_sigma
        out["banks"].append((depth, np.clip(bg_rgb + noise, 0, 255).astype(np.uint8)))
    for v in list(out.values()) + [a for pair in out["banks"] for a in pair]:
        if isinstance(v, np.ndarray):
            v.flags.writeable = False
    with _BACKGROUNDS_LOCK:
        _BACKGROUNDS[key] = out
        while len(_BACKGROUNDS) > _BACKGROUNDS_MAX:
            _BACKGROUNDS.popitem(last=False)
    return out
