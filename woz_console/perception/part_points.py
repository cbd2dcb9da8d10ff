"""A body part's 3D points from its labelled pixels (paper II-F input): lattice sampling, occlusion fill, symmetric clip, depth-noise estimate."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.mask_views import as_u8

def depth_noise_var(depth_m: np.ndarray, mask: np.ndarray) -> float:
    """Depth-noise variance (m^2) of a part, from second differences along rows inside it.

    For a smooth surface the second difference d(u-1) - 2 d(u) + d(u+1) is almost pure noise,
    with variance 6 sigma^2; steps (silhouettes, mixed pixels) are excluded by a robust clip.
    """
    x, y, w, h = cv2.boundingRect(as_u8(mask))
    if w < 3:
        return 0.0
    return depth_noise_var_crop(depth_m[y:y + h, x:x + w], mask[y:y + h, x:x + w])


def depth_noise_var_crop(depth_m: np.ndarray, mask: np.ndarray) -> float:
    """depth_noise_var on a crop already cut to the part's bounding box."""
    if mask.shape[1] < 3:
        return 0.0
    d = np.where(mask, depth_m, 0.0).astype(np.float64)
    left, mid, right = d[:, :-2], d[:, 1:-1], d[:, 2:]
    valid = (left > 0) & (mid > 0) & (right > 0)
    if valid.sum() < 20:
        return 0.0
    d2 = (left - 2.0 * mid + right)[valid]
    d2 = d2[np.abs(d2) < 0.15]  # silhouettes and mixed pixels
    sigma_mad = 1.4826 * float(np.median(np.abs(d2))) if d2.size else 0.0
    if sigma_mad > 0:
        d2 = d2[np.abs(d2) < 4.0 * sigma_mad]
    if d2.size < 20:
        return 0.0
    return float(np.mean(d2 ** 2) / 6.0)


def part_points(depth_m: np.ndarray, labels: np.ndarray, label: int, intrinsics: CameraIntrinsics, *,
                max_points: int, fill_from: tuple[int, ...] = (),
                midline_px: tuple[tuple[float, float], tuple[float, float]] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Backproject a part's labelled pixels with depth: ((N, 3) points_cam_m, (H, W) bool mask used).

    Subsampled on a regular pixel lattice anchored to the image, which keeps the sampling
    uniform over the image (what the moment formulas assume) and the result deterministic. fill_from: labels
    of parts that may lie in front of this one (arms over a trunk); their pixels enclosed by
    this part along a row are filled with this part's depth interpolated along the row
    (see fill_occlusions), so an arm across the chest does not punch a hole in its moments.
    """
    crop = _PartCrop.of(depth_m, labels, label, fill_from)
    if crop is None:
        return np.zeros((0, 3)), np.zeros(labels.shape, bool)
    mask = crop.mask
    if fill_from and midline_px is not None:
        mask = clip_symmetric(mask, np.isin(labels, fill_from), (crop.x, crop.y), midline_px)
    full = np.zeros(labels.shape, bool)
    full[crop.y:crop.y + mask.shape[0], crop.x:crop.x + mask.shape[1]] = mask
    return crop.points(mask, intrinsics, max_points), full


@dataclass(frozen=True)
class _PartCrop:
    """A part's bounding-box crop: its depth (occlusions filled) and pixel mask, at image offset (x, y).

    Built once per part and frame: the trunks' clipped and full point sets and the noise
    estimate all read the same crop (each used to redo the label test and the fill).
    """

    x: int
    y: int
    depth_m: np.ndarray  # (h, w) crop depth, enclosed occluder pixels filled
    mask: np.ndarray  # (h, w) bool: the part's pixels with depth, plus the filled ones
    own: np.ndarray  # (h, w) bool: the part's own labelled pixels (no fill, depth or not)

    @staticmethod
    def of(depth_m: np.ndarray, labels: np.ndarray, label: int, fill_from: tuple[int, ...]) -> "_PartCrop | None":
        x, y, w, h = cv2.boundingRect((labels == label).view(np.uint8))
        if w == 0:
            return None
        own = labels[y:y + h, x:x + w] == label
        depth = depth_m[y:y + h, x:x + w]
        mask = own & (depth > 0)
        if fill_from:
            occluder = np.isin(labels[y:y + h, x:x + w], fill_from)
            depth, mask = fill_occlusions(depth, mask, occluder)
        return _PartCrop(x, y, depth, mask, own)

    def points(self, mask: np.ndarray, intrinsics: CameraIntrinsics, max_points: int) -> np.ndarray:
        """(N, 3) points_cam_m of mask's pixels, at most ~max_points on a lattice anchored to the image."""
        n = int(np.count_nonzero(mask))
        if n > max_points:
            # a regular pixel lattice (every s-th row and column): uniform over the image and
            # symmetric, unlike every k-th pixel in raster order, which skews rows of even length
            s = int(np.ceil(np.sqrt(n / max_points)))
            r0, c0 = (-self.y) % s, (-self.x) % s
            vs, us = np.nonzero(mask[r0::s, c0::s])
            vs, us = vs * s + r0, us * s + c0
        else:
            vs, us = np.nonzero(mask)
        return intrinsics.backproject(us + self.x, vs + self.y, self.depth_m[vs, us])

    def noise_var_m2(self, depth_m: np.ndarray) -> float:
        """depth_noise_var of the part's own pixels (filled ones are interpolated, noise free)."""
        return depth_noise_var_crop(depth_m[self.y:self.y + self.own.shape[0], self.x:self.x + self.own.shape[1]],
                                    self.own)


def clip_symmetric(mask: np.ndarray, occluder_full: np.ndarray, origin: tuple[int, int],
                   midline_px: tuple[tuple[float, float], tuple[float, float]]) -> np.ndarray:
    """Per row, where an arm covers one end of the part, clip the other end to the same distance from its midline.

    A trunk whose one side is hidden by an arm in front of it (not enclosed, so not filled)
    shows an asymmetric slice of its surface; its moments then tilt toward the visible side
    (a yaw of 10-20 deg from a trunk facing the robot). The trunk is symmetric about its
    midline (a line through two (column, row) points, e.g. the head's and the lower trunk's
    centroids): keeping the same extent on both sides keeps the slice symmetric.
    mask: the part's crop at origin (x, y); occluder_full: (H, W) the occluding labels.
    """
    (c0, r0), (c1, r1) = midline_px
    if abs(r1 - r0) < 1.0:
        return mask
    x, y = origin
    out = mask.copy()
    W = occluder_full.shape[1]
    rows = np.nonzero(mask.any(axis=1))[0]
    if len(rows) == 0:
        return out
    # all rows at once (was a loop per row; the same float64 operations in the same order)
    sub = mask[rows]
    w = mask.shape[1]
    lo = np.argmax(sub, axis=1)
    hi = w - 1 - np.argmax(sub[:, ::-1], axis=1)
    row = rows + y
    mid = c0 + (row - r0) * (c1 - c0) / (r1 - r0) - x
    left_i, right_i = lo + x - 1, hi + x + 1
    left_occ = (left_i >= 0) & occluder_full[row, np.clip(left_i, 0, W - 1)]
    right_occ = (right_i < W) & occluder_full[row, np.clip(right_i, 0, W - 1)]
    dl, dr = mid - lo, hi - mid
    cut_right = left_occ & ~right_occ & (0 < dl) & (dl < dr)  # keep up to the mirrored left end
    cut_left = right_occ & ~left_occ & (0 < dr) & (dr < dl)
    cols = np.arange(w)
    if cut_right.any():
        start = np.floor(mid + dl).astype(np.int64) + 1  # >= 1: dl > 0 and mid > lo >= 0
        out[rows[cut_right]] &= cols[None, :] < start[cut_right][:, None]
    if cut_left.any():
        end = np.ceil(mid - dr).astype(np.int64)
        out[rows[cut_left]] &= cols[None, :] >= end[cut_left][:, None]
    return out


def fill_occlusions(depth_m: np.ndarray, mask: np.ndarray, occluder: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fill occluder pixels enclosed by a part's pixels (on their row or column) with interpolated depth.

    Only enclosed gaps are filled — part pixels on both sides along the row (an arm across the
    chest) or above and below along the column (arms across the whole width): where an arm
    covers the part's edge the true outline is unknown, and guessing it would bias the breadth.
    Where both directions apply the two interpolations are averaged.
    Returns (depth, mask) with the filled pixels added.
    """
    gaps = occluder & ~mask
    if not gaps.any():
        return depth_m, mask
    d = depth_m.astype(np.float64)
    total = np.zeros_like(d)
    count = np.zeros(d.shape, np.int32)
    for img_d, img_m, img_g, tot, cnt in ((d, mask, gaps, total, count), (d.T, mask.T, gaps.T, total.T, count.T)):
        idx = np.arange(img_d.shape[1], dtype=np.float64)
        for r in np.nonzero(img_g.any(axis=1))[0]:
            have = np.nonzero(img_m[r])[0]
            if len(have) < 2:
                continue
            fill = np.nonzero(img_g[r])[0]
            fill = fill[(fill > have[0]) & (fill < have[-1])]
            if len(fill) == 0:
                continue
            tot[r, fill] += np.interp(idx[fill], idx[have], img_d[r, have])
            cnt[r, fill] += 1
    filled = count > 0
    out_d = d.copy()
    out_d[filled] = total[filled] / count[filled]
    return out_d.astype(depth_m.dtype), mask | filled


def hidden_flank_breadth(crop: _PartCrop, labels: np.ndarray, occluders: tuple[int, ...], depth_m: np.ndarray,
                         fx: float, *, behind_m: float | None = 0.03,
                         percentile: float = 90.0, min_share: float = 0.0) -> tuple[float, float]:
    """(share of the part's rows with an end hidden by an occluder, a high percentile of its rows' half-widths in metres).

    A row's end is hidden when the pixel just beyond it is an occluder (an arm in front of the
    trunk: hands clasped in front of the belly, hands on the hips) not more than behind_m
    behind the row's end pixel (an arm beside or behind the trunk hides nothing; the same test
    as trunk_facing's slices). Where most rows have a hidden end, the visible pixels' lateral
    spread is not the part's breadth (the flanks are under the arms); each row's extent
    between its outermost own pixels is a lower bound of the section's width there, so a high
    percentile of them is the best measured breadth. Widths are pixels x the row's mean depth / fx.
    A share below min_share returns (share, 0.0) without measuring the widths (the caller does
    not use them then).
    """
    own = crop.own
    h, w = own.shape
    if h == 0 or w == 0:
        return 0.0, 0.0
    lo = np.argmax(own, axis=1)
    hi = w - 1 - np.argmax(own[:, ::-1], axis=1)
    filled = own[np.arange(h), lo]  # rows holding any of the part's pixels
    if not filled.any():
        return 0.0, 0.0
    W = labels.shape[1]
    v = np.arange(crop.y, crop.y + h)
    is_occluder = np.zeros(256, bool)
    is_occluder[list(occluders)] = True
    hidden = np.zeros(h, bool)
    for end, step in ((lo, -1), (hi, 1)):
        u_end = end + crop.x
        u_n = u_end + step
        inside = (u_n >= 0) & (u_n < W)
        u_n = np.clip(u_n, 0, W - 1)
        hides = is_occluder[labels[v, u_n]] & inside
        if behind_m is not None:
            z_end, z_n = depth_m[v, u_end], depth_m[v, u_n]
            hides &= ~((z_end > 0) & (z_n > z_end + behind_m))
        hidden |= hides
    share = float(np.count_nonzero(hidden & filled)) / float(np.count_nonzero(filled))
    if share < min_share:
        return share, 0.0
    # the crop's depth at the part's own pixels is the frame's (only occluder pixels are filled)
    z = np.where(own, crop.depth_m, 0.0)
    cnt = np.count_nonzero(z > 0, axis=1)
    zrow = z.sum(axis=1) / np.maximum(cnt, 1)  # the row's mean depth
    ok = filled & (cnt > 0)
    half_m = 0.5 * (hi - lo + 1)[ok] * zrow[ok] / fx
    return share, float(np.percentile(half_m, percentile)) if len(half_m) else 0.0
