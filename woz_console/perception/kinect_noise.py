"""Kinect v1 depth noise: a reading's axial sd, one disparity step, and the largest step between neighbours on one surface."""

from __future__ import annotations

import numpy as np

from woz_console.perception.segmentation_config import ForegroundConfig


def kinect_axial_sigma_m(z_m):
    """A Kinect v1 reading's axial noise (sd) at depth z: 0.0012 + 0.0019 (z - 0.4)^2 m
    (Nguyen, Izadi & Lovell 2012); the dtype of z (an array, or a float)."""
    sigma = np.asarray(z_m) - 0.4
    sigma = np.square(sigma, out=sigma) if isinstance(sigma, np.ndarray) else np.square(sigma)
    sigma *= 0.0019
    sigma += 0.0012
    return sigma


def kinect_disparity_step_m(z_m, cfg: ForegroundConfig):
    """One disparity step of a Kinect v1 at depth z: z^2 / (8 f b) (1/8-pixel disparity units,
    Khoshelham & Elberink 2012; f, b from ForegroundConfig); the dtype of z."""
    step = np.square(z_m)
    step /= 8.0 * cfg.ir_focal_px * cfg.baseline_m
    return step


def kinect_edge_threshold_m(z_m: np.ndarray, cfg: ForegroundConfig) -> np.ndarray:
    """Largest depth step between neighbours on one surface (see ForegroundConfig.edge_sigmas)."""
    z = np.asarray(z_m)
    sigma = kinect_axial_sigma_m(z)
    step = kinect_disparity_step_m(z, cfg)
    step += sigma
    step *= cfg.edge_sigmas
    return np.maximum(step, cfg.edge_min_m, out=step)
