"""Kinect v1 depth realism: disparity quantisation, z²-growing noise, projector shadow, edge loss, holes."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.registration import KINECT_V1_DISPARITY, DisparityModel


@dataclass(frozen=True)
class KinectDepthConfig:
    """How the synthetic depth departs from the true surface, with sources.

    - Quantisation: the Kinect reports 11-bit disparity codes; metres come from
      kinect_io.registration's model z = 1/(a*raw + b) (Burrus / Magnenat fit), so the step
      is |a| z² (~3 mm at 1 m, ~1.2 cm at 2 m, ~4.9 cm at 4 m).
    - Axial noise: Nguyen, Izadi & Lovell (2012), "Modeling Kinect sensor noise for improved 3D
      reconstruction and tracking", 3DIMPVT: sigma_z = 0.0012 + 0.0019 (z - 0.4)² m. Added
      before quantisation, partly spatially correlated (the sensor's block matching
      correlates neighbours).
    - Projector shadow: the IR projector sits ~7.5 cm to the +x side of the IR camera
      (Khoshelham & Elberink 2012, "Accuracy and resolution of Kinect depth data", Sensors
      12(2)); background pixels that the projector cannot see past a nearer surface have no
      reading, a band of width f*b*(1/z_near - 1/z_far) px on the -x (image left) side.
    - Range: nothing below 0.5 m or beyond 4 m (this project's spec; the device's own
      practical range is ~0.5-4.5 m for good data).
    - Edges: readings across a depth jump are lost with probability edge_drop_p (block matching
      fails where the window straddles two surfaces); small random holes (speckle dropouts),
      more on dark, IR-absorbing materials (hair, black cloth).
    - Registration border: the registered depth of a real Kinect v1 has no readings in a strip
      at the left image edge (the IR camera's field does not cover it after registration).
    """

    model: DisparityModel = DisparityModel(a=KINECT_V1_DISPARITY.a, b=KINECT_V1_DISPARITY.b,
                                           min_depth_m=0.5, max_depth_m=4.0)
    noise_base_m: float = 0.0012
    noise_quad_m: float = 0.0019
    noise_offset_m: float = 0.4
    noise_correlated_frac: float = 0.6
    projector_baseline_m: float = 0.075
    projector_focal_px: float = 580.0   # IR camera focal length (Burrus calibration ~ 580-590 px)
    edge_jump_rel: float = 0.06         # a depth jump > 6 % between neighbours is an edge
    edge_drop_p: float = 0.55
    hole_rate: float = 0.0002            # fraction of pixels starting a hole seed per frame
    dark_material_drop_p: float = 0.002
    left_border_px: int = 8


DEFAULT_KINECT = KinectDepthConfig()


def noise_sigma_m(z_m: np.ndarray, cfg: KinectDepthConfig = DEFAULT_KINECT) -> np.ndarray:
    """Axial noise standard deviation (metres) at depth z (Nguyen et al. 2012)."""
    return cfg.noise_base_m + cfg.noise_quad_m * (np.asarray(z_m) - cfg.noise_offset_m) ** 2


def quantise(z_m: np.ndarray, cfg: KinectDepthConfig = DEFAULT_KINECT) -> np.ndarray:
    """Round depth to the nearest 11-bit disparity code and back (0 = no reading / out of range)."""
    m = cfg.model
    z = np.asarray(z_m, dtype=np.float32)
    ok = np.isfinite(z) & (z > 0)
    # raw = rint((1 / z - b) / a); zq = 1 / (a raw + b): the same float32 operations in the same
    # order as the plain expression, computed in one buffer (speed only; bit-identical).
    t = np.where(ok, z, np.float32(1.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(1.0, t, out=t)
        np.subtract(t, m.b, out=t)
        np.divide(t, m.a, out=t)
        np.rint(t, out=t)
        np.multiply(m.a, t, out=t)
        np.add(t, m.b, out=t)
        np.divide(1.0, t, out=t)
    ok &= t >= m.min_depth_m
    ok &= t <= m.max_depth_m
    np.copyto(t, np.float32(0.0), where=~ok)
    return t


def projector_shadow(z_m: np.ndarray, cfg: KinectDepthConfig = DEFAULT_KINECT,
                     fx_px: float | None = None) -> np.ndarray:
    """(H, W) bool: pixels the IR projector (offset +x) cannot illuminate.

    With the projector at +b along x, pixel u of depth z lands at projector column
    u - f b / z. A pixel is shadowed when some pixel to its right lands at or left of it
    (a reverse running minimum along each row).
    """
    f = cfg.projector_focal_px if fx_px is None else fx_px
    z = np.where(np.isfinite(z_m) & (z_m > 0), z_m, 1e6).astype(np.float32)
    H, W = z.shape
    u = np.arange(W, dtype=np.float32)[None, :]
    up = u - f * cfg.projector_baseline_m / z
    rev_min = np.minimum.accumulate(up[:, ::-1], axis=1)[:, ::-1]
    right_min = np.empty_like(rev_min)
    right_min[:, :-1] = rev_min[:, 1:]
    right_min[:, -1] = np.inf
    return up >= right_min - 0.25


def depth_edges(z_m: np.ndarray, cfg: KinectDepthConfig = DEFAULT_KINECT) -> np.ndarray:
    """(H, W) bool: pixels next to a relative depth jump larger than cfg.edge_jump_rel."""
    z = np.where(np.isfinite(z_m), z_m, 20.0).astype(np.float32)
    k = np.ones((3, 3), np.uint8)
    zmax = cv2.dilate(z, k)
    zmin = cv2.erode(z, k)
    return (zmax - zmin) > cfg.edge_jump_rel * zmin


@dataclass(frozen=True, eq=False)
class SensorPrep:
    """The part of sensor_depth that depends only on the true surface, not on the frame's noise
    draws: a held pose's body layer computes it once and re-uses it every frame (speed only; the
    output is bit-identical to computing it per frame)."""

    valid: np.ndarray       # (H, W) bool, a surface is there
    zt: np.ndarray          # (H, W) float32 true depth, 0 where no surface
    sigma_m: np.ndarray     # (H, W) float32 axial noise sigma at zt
    sigma_on_m: np.ndarray  # (H, W) float32 sigma_m on the surface, 0 where there is none
    zq_clean: np.ndarray    # (H, W) float32 quantised noise-free reading
    in_range: np.ndarray    # (H, W) bool, a surface inside the working range
    lost_static: np.ndarray  # (H, W) bool, out of range or in the projector's shadow
    edges: np.ndarray       # (H, W) bool, next to a depth jump


def prepare_sensor(z_true: np.ndarray, *, cfg: KinectDepthConfig = DEFAULT_KINECT, fx_px: float = 525.0,
                   shadow: bool = True) -> SensorPrep:
    """The noise-independent part of sensor_depth for a true depth image (see SensorPrep)."""
    valid = np.isfinite(z_true) & (z_true > 0)
    zt = np.where(valid, z_true, 0).astype(np.float32)
    # The range limits act on the true surface (a far wall ends along its iso-depth line, not
    # in a dither of noisy readings around 4 m).
    lost = ~valid | (zt < cfg.model.min_depth_m) | (zt > cfg.model.max_depth_m)
    in_range = ~lost
    if shadow:
        lost = lost | (projector_shadow(np.where(valid, z_true, np.inf), cfg, fx_px) & valid)
    edges = depth_edges(np.where(valid, z_true, np.inf), cfg)
    sigma = noise_sigma_m(zt, cfg).astype(np.float32)
    return SensorPrep(valid=valid, zt=zt, sigma_m=sigma, sigma_on_m=np.where(valid, sigma, np.float32(0.0)),
                      zq_clean=quantise(zt, cfg), in_range=in_range, lost_static=lost, edges=edges)


def sensor_depth_prepared(prep: SensorPrep, noise_std: np.ndarray, uniform: tuple[np.ndarray, np.ndarray], *,
                          dark: np.ndarray | None = None, cfg: KinectDepthConfig = DEFAULT_KINECT) -> np.ndarray:
    """sensor_depth's per-frame part: this frame's noise and dropouts on a prepared surface."""
    # zt + noise * sigma on the surface (float addition commutes exactly); off it zt is +0 and
    # the (finite) noise times a sigma of 0 is +-0, so z is +0 there: the same bits as setting
    # it to 0 afterwards, without the mask's pass
    z = noise_std * prep.sigma_on_m
    z += prep.zt
    out = quantise(z, cfg)
    # noise pushing a just-in-range surface out of range: keep its noise-free reading
    np.copyto(out, prep.zq_clean, where=(out == 0) & prep.in_range)
    u1, u2 = uniform
    lost = u1 < cfg.edge_drop_p
    lost &= prep.edges
    lost |= prep.lost_static
    # Random holes: seeds dilated into small blobs (speckle / IR dropouts).
    seeds = (u2 < cfg.hole_rate).view(np.uint8)
    if dark is not None:
        seeds = seeds | (dark & (u2 > 1.0 - cfg.dark_material_drop_p)).view(np.uint8)
    holes = cv2.dilate(seeds, _HOLE_KERNEL)
    lost |= holes.view(bool)
    np.copyto(out, np.float32(0.0), where=lost)
    return out


_HOLE_KERNEL = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))


def sensor_depth(z_true: np.ndarray, rng: np.random.Generator, *, dark: np.ndarray | None = None,
                 noise_std: np.ndarray | None = None, uniform: tuple[np.ndarray, np.ndarray] | None = None,
                 cfg: KinectDepthConfig = DEFAULT_KINECT, fx_px: float = 525.0,
                 shadow: bool = True, prep: SensorPrep | None = None) -> np.ndarray:
    """What a Kinect v1 reports for a true depth image (inf/0 = no surface).

    Args:
        z_true: (H, W) float32 true depth (metres).
        rng: per-frame generator (determinism per seed and frame).
        dark: optional (H, W) bool of IR-absorbing pixels (hair, black cloth).
        noise_std: optional (H, W) float32 standard-normal field (a pre-drawn bank slice);
            drawn from rng when None.
        uniform: optional two (H, W) float32 U(0, 1) fields (bank slices) for the edge and hole
            draws; drawn from rng when None.
        prep: prepare_sensor(z_true, ...) computed earlier for this same surface (speed only).
    Returns:
        (H, W) float32 metres, 0 = no reading.
    """
    H, W = z_true.shape
    if prep is None:
        prep = prepare_sensor(z_true, cfg=cfg, fx_px=fx_px, shadow=shadow)
    if noise_std is None:  # drawn before the uniform fields (the generator's order is part of the output)
        white = rng.standard_normal((H, W)).astype(np.float32)
        smooth = cv2.GaussianBlur(rng.standard_normal((H, W)).astype(np.float32), (0, 0), 1.5) * 2.4
        c = cfg.noise_correlated_frac
        noise_std = np.sqrt(1 - c * c) * white + c * smooth
    if uniform is None:
        uniform = (rng.random((H, W), np.float32), rng.random((H, W), np.float32))
    return sensor_depth_prepared(prep, noise_std, uniform, dark=dark, cfg=cfg)
