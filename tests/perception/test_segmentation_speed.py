"""Session 8's cheaper measurements stay within their stated bounds of the full ones: the person's
depth on a lattice, the trunk's front surface solved by cv2, float32 ray grids."""

from dataclasses import replace

import numpy as np
import pytest

from kinect_io.frames import CameraIntrinsics
from p1_constructed_scene import person_frame
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.body_geometry import _ray_grids
from woz_console.perception.trunk_front import _front_points

CFG = SegmentationConfig()


@pytest.mark.parametrize("dist_m", [1.2, 3.4])
def test_person_depth_on_the_lattice_is_the_full_median_within_a_few_mm(dist_m):
    frame, _ = person_frame(dist_m=dist_m, noise_m=0.004)
    full_cfg = replace(CFG, foreground=replace(CFG.foreground, depth_median_step=1))
    fast = extract_foreground(frame, config=CFG)
    full = extract_foreground(frame, config=full_cfg)
    assert fast.found and full.found
    assert CFG.foreground.depth_median_step == 2
    # the same silhouette; only the median's sample differs (the config's bound: ~3 mm)
    assert np.array_equal(fast.mask, full.mask)
    assert abs(fast.person_depth_m - full.person_depth_m) < 0.005


def _chest_with_forearm(n_side: int, seed: int):
    """A curved chest (quadratic depth over lateral a, height b; noise 6 mm as at 2 m) with a
    forearm-sized patch 8 cm in front of it; flat (a, b, z) arrays in image order, and the patch."""
    rng = np.random.default_rng(seed)
    b, a = np.meshgrid(np.linspace(1.0, 1.4, n_side), np.linspace(-0.16, 0.16, n_side), indexing="ij")
    a, b = a.ravel(), b.ravel()
    z = 2.0 + 1.8 * a * a + 0.3 * (b - 1.2) ** 2 + 0.05 * a + rng.normal(0.0, 0.006, a.size)
    arm = (np.abs(b - 1.15) < 0.04) & (a > -0.12) & (a < 0.10)
    z[arm] -= 0.08
    return z, a, b, arm


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_front_surface_by_cv2_solve_finds_the_forearm_and_nothing_else(seed):
    z, a, b, arm = _chest_with_forearm(160, seed)
    front, _ = _front_points(z, a, b, CFG.trunks)
    # (8 cm in front of a 6 mm-noise chest: every forearm point, next to no chest point)
    assert front[arm].mean() > 0.99 and front[~arm].mean() < 0.002


def test_float32_ray_grids_give_heights_within_an_ulp_of_float64():
    intr = CameraIntrinsics(fx=580.0, fy=580.0, cx=319.5, cy=239.5)
    up = (0.02, -0.99, 0.1)
    up_ray, lat_ray = _ray_grids((480, 640), intr, up)
    assert up_ray.dtype == np.float32 and lat_ray.dtype == np.float32
    z = np.random.default_rng(3).uniform(0.8, 4.0, (480, 640)).astype(np.float32)
    u = (np.arange(640) - intr.cx) / intr.fx
    v = (np.arange(480) - intr.cy) / intr.fy
    exact = z.astype(np.float64) * (up[0] * u[None, :] + up[1] * v[:, None] + up[2])
    # metres: a few float32 ulps at 4 m (4.8e-7 each), nothing a 1 cm threshold could see
    assert np.max(np.abs(z * up_ray - exact)) < 2e-6
