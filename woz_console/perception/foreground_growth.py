"""Paper II-C, step 1, at full resolution: the person's thin limb ends the downsampled foreground loses (ForegroundConfig.grow_full_resolution)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.kinect_noise import (kinect_axial_sigma_m, kinect_disparity_step_m,
                                               kinect_edge_threshold_m)
from woz_console.perception.mask_views import label_mask
from woz_console.perception.segmentation_config import ForegroundConfig

if TYPE_CHECKING:
    from woz_console.perception.floor_plane import FloorPlane


def on_far_wall(z: np.ndarray, ray_dot_wall: np.ndarray, offset_m: float, cfg: ForegroundConfig) -> np.ndarray:
    """Readings on the room's far wall or behind it: less than far_wall_sigmas x the axial noise
    plus one disparity step at their depth in front of it (ForegroundConfig.far_wall_sigmas).
    z: float32 depths (0: no reading); ray_dot_wall: the wall's normal . each pixel's ray (z = 1),
    FloorPlane.ray_dot_wall."""
    # z r - offset > -(k sigma(z) + step(z)), with sigma = s0 + s2 (z - 0.4)^2 and step = z^2 / (8 f b)
    # (kinect_noise), is a quadratic in z: z (A z + r + B) > offset - C -- three passes, no temporaries
    k = cfg.far_wall_sigmas
    s0, s2 = float(kinect_axial_sigma_m(0.4)), float(kinect_axial_sigma_m(1.4) - kinect_axial_sigma_m(0.4))
    a2 = k * s2 + float(kinect_disparity_step_m(1.0, cfg))
    b1, c0 = -0.8 * k * s2, k * (s0 + 0.16 * s2)
    t = cv2.scaleAdd(z, a2, ray_dot_wall)
    t += b1
    t *= z
    on = t > offset_m - c0
    if offset_m - c0 <= 0:
        on &= z > 0
    return on


def near_side_free(z: np.ndarray, valid: np.ndarray, cfg: ForegroundConfig, with_same: bool = False):
    """valid pixels with no 4-neighbour nearer than them across a depth edge.

    The edge rule of _edge_free, cutting only an edge's far side: surfaces on either side are
    still separated (the far one loses its border pixels) while the near one -- a hand or
    forearm in front of what is behind it -- keeps all of its pixels, however thin it is.
    with_same: also return, per direction, (slice a, slice b, pairs of valid neighbours on one
    surface).
    """
    # (the threshold grows with depth, so an edge's step is judged by its near side's: a is
    # beyond b's surface when z_a > z_b + thr(z_b) -- one compare per direction)
    reach = kinect_edge_threshold_m(z, cfg)
    reach += z
    out = valid.copy()
    same = []
    for a, b in (((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
                 ((slice(1, None), slice(None)), (slice(None, -1), slice(None)))):
        pair = valid[a] & valid[b]
        cut_a = z[a] > reach[b]  # a is farther than its neighbour b across an edge
        cut_a &= pair
        cut_b = z[b] > reach[a]
        cut_b &= pair
        out[a] &= ~cut_a
        out[b] &= ~cut_b
        if with_same:
            pair &= ~cut_a
            pair &= ~cut_b
            same.append((a, b, pair))
    return (out, same) if with_same else out


def grow_full_resolution(labels: np.ndarray, labs: list[int], depth: np.ndarray, ds: int, cfg: ForegroundConfig,
                          floor: FloorPlane | None, intr: CameraIntrinsics, bbox: tuple[int, int, int, int],
                          background: np.ndarray | None, depth_m: float) -> tuple[np.ndarray, tuple[int, int]]:
    """The person at full resolution: every reading connected to the downsampled components labs
    through neighbours on one surface (ForegroundConfig.grow_full_resolution).

    The downsampled grid's rule at full resolution, in the components' box (bbox, downsampled
    (y0, x0, y1, x1)) plus a few pixels: readings in range, above the floor and in front of the
    background; components of those with no nearer 4-neighbour across a depth edge
    (near_side_free: a part a few pixels thin keeps its pixels); the components the coarse
    samples fall in, plus their rim pixels within an edge step of a neighbour inside. A
    no-reading pixel takes the nearest reading of its 3x3 neighbourhood for the connectivity
    only (a Kinect loses readings at a thin part's narrowest point: a wrist seen edge-on) and is
    the person's only when enclosed (a 3x3 closing), as in _refine_full. Where the person reaches
    the box's side the box grows by grow_margin_m there, once (a hand past the forearm's end).
    Returns the mask of the box and the box's (y0, x0).
    """
    H, W = depth.shape
    pad = ds + 1
    box = [max(0, bbox[0] * ds - pad), max(0, bbox[1] * ds - pad),
           min(H, bbox[2] * ds + pad), min(W, bbox[3] * ds + pad)]
    reach = int(math.ceil(cfg.grow_margin_m * intr.fx / max(depth_m, cfg.min_depth_m)))
    for attempt in range(2):
        y0, x0, y1, x1 = box
        grown = _grow_in_box(labels, labs, depth, ds, cfg, floor, intr, background, box)
        if attempt:
            break
        # (a side at the image border cannot grow)
        sides = (y0 > 0 and grown[0].any(), x0 > 0 and grown[:, 0].any(),
                 y1 < H and grown[-1].any(), x1 < W and grown[:, -1].any())
        if not any(sides):
            break
        box = [max(0, y0 - reach) if sides[0] else y0, max(0, x0 - reach) if sides[1] else x0,
               min(H, y1 + reach) if sides[2] else y1, min(W, x1 + reach) if sides[3] else x1]
    return grown, (y0, x0)


def add_limb_ends(keep: np.ndarray, grown: np.ndarray, at: tuple[int, int], cfg: ForegroundConfig,
                   ds: int) -> np.ndarray:
    """The refined silhouette keep (placed at (y, x) = at in grown's box) plus the parts of the
    growth grown that reach beyond it: limb ends the coarse grid lost (ForegroundConfig.limb_end_band_px).

    Grown pixels within the band of keep's border are edge noise (mixed pixels, the coarse
    cell's quantisation) and follow the coarse answer; a grown region reaching past the band is
    a limb end and is added with the band pixels that join it to the silhouette (those within
    the band's width of it). Returns the mask on grown's box.
    """
    out = np.zeros(grown.shape, np.uint8)
    out[at[0]:at[0] + keep.shape[0], at[1]:at[1] + keep.shape[1]] = keep.view(np.uint8)
    added = grown.view(np.uint8) & ~out  # (0/1 & 0xFE / 0xFF)
    added &= 1
    if not added.any():
        return out.view(bool)
    band = cfg.limb_end_band_px if cfg.limb_end_band_px > 0 else ds + 1
    # the band: pixels within band px of the silhouette in x and y (a square dilation, so a
    # widened border's corners are in it too)
    square = np.ones((2 * band + 1, 2 * band + 1), np.uint8)
    far = added & ~cv2.dilate(out, square)
    if far.any():
        # with the band pixels that join it: within the band's width of the far part
        near = cv2.dilate(far, square)
        near &= added
        out |= near
    return out.view(bool)


def _grow_in_box(labels: np.ndarray, labs: list[int], depth: np.ndarray, ds: int, cfg: ForegroundConfig,
                 floor: FloorPlane | None, intr: CameraIntrinsics, background: np.ndarray | None,
                 box: list[int]) -> np.ndarray:
    """grow_full_resolution's rule in one full-resolution box (y0, x0, y1, x1)."""
    H, W = depth.shape
    y0, x0, y1, x1 = box
    d = depth[y0:y1, x0:x1]
    reading8 = cv2.compare(d, 0.0, cv2.CMP_GT)  # 0 / 255
    reading = (reading8 & 1).view(bool)
    # a no-reading pixel's depth for the connectivity: the nearest reading of its 3x3
    # neighbourhood (cv2: no reading -> FLT_MAX, the min filter, the readings copied back;
    # FLT_MAX where there is no reading nearby -> 0)
    far = cv2.threshold(d, 0.0, float(np.finfo(np.float32).max), cv2.THRESH_BINARY_INV)[1]
    zc = cv2.erode(cv2.add(d, far), np.ones((3, 3), np.uint8))
    cv2.copyTo(d, reading8, zc)
    cv2.threshold(zc, 1e30, 0.0, cv2.THRESH_TOZERO_INV, dst=zc)
    valid = cv2.compare(zc, cfg.min_depth_m, cv2.CMP_GT)
    valid &= cv2.compare(zc, cfg.max_depth_m, cv2.CMP_LT)
    if background is not None:
        bg = background[y0:y1, x0:x1]
        valid[(bg > 0) & (zc >= bg - cfg.background_tol_m)] = 0
    if floor is not None:
        height = zc * floor.ray_dot_up((H, W), intr, 1)[y0:y1, x0:x1]
        height += floor.camera_height_m
        valid &= cv2.compare(height, cfg.floor_tol_m, cv2.CMP_GT)
    valid &= 1  # (cv2.compare's 0 / 255 as 0 / 1: a bool view)
    valid = valid.view(bool)
    free, same = near_side_free(zc, valid, cfg, with_same=True)
    if floor is not None and floor.far_wall is not None and cfg.far_wall_sigmas > 0:
        # (as on the grid: the wall's readings in no component, still readings for the edge test)
        free &= ~on_far_wall(zc, floor.ray_dot_wall((H, W), intr, 1)[y0:y1, x0:x1], floor.far_wall[3], cfg)
    # the coarse samples of the components: full-resolution pixels (ds i, ds j), as strided views
    cy0, cx0 = -(-y0 // ds), -(-x0 // ds)
    coarse = label_mask(labels[cy0:-(-y1 // ds), cx0:-(-x1 // ds)], labs)
    on_grid = (slice(cy0 * ds - y0, None, ds), slice(cx0 * ds - x0, None, ds))
    n_lab, lab = cv2.connectedComponents(free.view(np.uint8), connectivity=4)
    lab_s = lab[on_grid]
    coarse = coarse[:lab_s.shape[0], :lab_s.shape[1]]
    # (label 0 is every pixel that is not free)
    touched = np.bincount(lab_s[coarse], minlength=n_lab) > 0
    touched[0] = False
    grown = touched.take(lab)
    # rim: a valid pixel on one surface with a 4-neighbour inside (the edge test had cut it)
    (a, b, same_h), (c, e, same_v) = same
    rim = np.zeros(d.shape, bool)
    rim[a] |= same_h & grown[b]
    rim[b] |= same_h & grown[a]
    rim[c] |= same_v & grown[e]
    rim[e] |= same_v & grown[c]
    grown |= rim
    grown &= reading
    grown[on_grid][:coarse.shape[0], :coarse.shape[1]] |= coarse
    # enclosed no-reading pixels stay the person's, as in _refine_full
    g8 = grown.view(np.uint8)
    closed = cv2.morphologyEx(g8, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    closed &= (~reading).view(np.uint8)
    g8 |= closed
    return grown
