"""Paper Table I, step 4: per skin region N_i, P_i, e_i and its case (head, lower arm, 3a, 3b, 4, noise)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.mask_views import as_u8
from woz_console.perception.partial_sort import np_median
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig, TableIConfig
from woz_console.perception.types import Box, SkinRegion, SkinRegions

CASES = ("head", "lower_arm", "crossed_arms", "two_touching", "all_three", "noise")
MAX_NOISE_REGIONS_KEPT = 5  # noise regions are removed from the map; the largest few are reported


_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


def region_shape(mask: np.ndarray) -> tuple[int, float, float]:
    """(N_i, P_i, e_i) of one region: pixel count, boundary-pixel count, moment-ellipse eccentricity.

    P_i counts region pixels with a 4-neighbour outside the region. e_i = sqrt(1 - l2/l1) of
    the second central moments' eigenvalues (0 = circle, -> 1 = line).
    """
    n, perim, ecc, _ = region_shape_moments(mask)
    return n, perim, ecc


def region_shape_moments(mask: np.ndarray) -> tuple[int, float, float, dict | None]:
    """region_shape's (N_i, P_i, e_i) and the region's cv2.moments (None when empty): its
    centroid m10 / m00, m01 / m00 is the pixels' mean position exactly (integer sums)."""
    m = mask.astype(np.uint8)
    n = cv2.countNonZero(m)
    if n == 0:
        return 0, 0.0, 0.0, None
    inner = cv2.erode(m, _CROSS, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    perim = float(n - cv2.countNonZero(inner))
    mo = cv2.moments(m, binaryImage=True)
    _, _, ecc, _ = moment_ellipse(mo)
    return n, perim, ecc, mo


def moment_ellipse(mo: dict) -> tuple[float, float, float, float]:
    """(l1, l2, eccentricity, major-axis angle theta) of a region from its cv2.moments.

    l1 >= l2: the second central moments' eigenvalues per pixel (variances along the axes);
    eccentricity = sqrt(1 - l2/l1) (0 = circle, -> 1 = line); theta in radians, image axes.
    """
    n = mo["m00"]
    if n <= 0:
        return 0.0, 0.0, 0.0, 0.0
    mu20, mu02, mu11 = mo["mu20"] / n, mo["mu02"] / n, mo["mu11"] / n
    common = math.sqrt(max(0.0, ((mu20 - mu02) / 2) ** 2 + mu11 ** 2))
    l1 = (mu20 + mu02) / 2 + common
    l2 = (mu20 + mu02) / 2 - common
    ecc = math.sqrt(max(0.0, 1.0 - l2 / l1)) if l1 > 1e-12 else 0.0
    return l1, l2, min(ecc, 1.0), 0.5 * math.atan2(2 * mu11, mu20 - mu02)


def table_i_case(n_px: int, perimeter_px: float, eccentricity: float, depth_m: float,
                 intrinsics: CameraIntrinsics, cfg: TableIConfig) -> str:
    """Paper Table I, eqs. (1)-(12) in order, thresholds projected at the region's depth.

    Areas scale with f^2 / z^2 and perimeters with f / z (pinhole camera).
    """
    z = max(depth_m, 0.3)
    a = intrinsics.fx * intrinsics.fy / (z * z)  # pixels per m^2
    p = math.sqrt(intrinsics.fx * intrinsics.fy) / z  # pixels per m
    # Boundary pixels lie on the outline and count half: the digitised region overstates the
    # true area by ~0.5 P_i pixels (12 % for a head at 3.4 m, 3 % at 1 m).
    N, P, e = n_px - 0.5 * perimeter_px, perimeter_px, eccentricity
    n_noise = cfg.noise_area_m2 * a
    if N < n_noise:
        return "noise"
    NH0, NH1 = cfg.head_area_min_m2 * a, cfg.head_area_max_m2 * a
    PH0, PH1 = cfg.head_perimeter_min_m * p, cfg.head_perimeter_max_m * p
    eH = cfg.head_eccentricity_max
    PLA0, PLA1 = cfg.lower_arm_perimeter_min_m * p, cfg.lower_arm_perimeter_max_m * p
    NLA1 = cfg.lower_arm_area_max_m2 * a
    NCA1, PCA1, eCA = cfg.crossed_area_max_m2 * a, cfg.crossed_perimeter_max_m * p, cfg.crossed_eccentricity_max
    PCA0 = cfg.crossed_perimeter_min_m * p
    NT1, PT0, PT1 = cfg.touching_area_max_m2 * a, cfg.touching_perimeter_min_m * p, cfg.touching_perimeter_max_m * p
    # Case 1, eqs. (1)-(3)
    if NH0 < N < NH1 and PH0 < P < PH1 and 0 <= e < eH:
        return "head"
    # Case 2, eqs. (4)-(6) (upper area bound: see TableIConfig.lower_arm_area_max_m2)
    if n_noise <= N < NLA1 and PLA0 < P < PLA1 and eH < e < 1:
        return "lower_arm"
    # Case 3(a), eqs. (7)-(9) (eq. (8)'s lower bound: see TableIConfig.crossed_perimeter_min_m)
    if NH1 < N < NCA1 and PCA0 < P < PCA1 and eH < e < eCA:
        return "crossed_arms"
    # Case 3(b), eqs. (10)-(12) (eq. (11)'s lower bound: see TableIConfig.touching_perimeter_min_m)
    if NCA1 < N < NT1 and PT0 < P < PT1 and 0 <= e < 1:
        return "two_touching"
    # Case 4: none of the above -- if big enough to hold a head and two lower arms
    # (TableIConfig.case4_min_area_m2); smaller leftovers are two parts (3b) or one part.
    if N >= cfg.case4_min_area_m2 * a:
        return "all_three"
    if N > NH1:
        return "two_touching"
    if N < NH0 or e >= eH:
        return "lower_arm"
    return "head"


@dataclass(frozen=True, eq=False)
class SkinComponents:
    """A skin mask's 8-connected components, labelled on its bounding box (x, y, w, h; w == 0:
    no skin). rejoin_fragments and classify_skin_regions both need them; when rejoin_fragments
    joined nothing the mask is unchanged and one labelling serves both."""

    box: tuple[int, int, int, int]
    n_labels: int
    labels: np.ndarray | None  # (h, w) int32, 0 = no skin
    stats: np.ndarray | None  # cv2.connectedComponentsWithStats rows


def skin_components(skin_mask: np.ndarray) -> SkinComponents:
    m = as_u8(skin_mask)
    x, y, w, h = cv2.boundingRect(m)
    if w == 0:
        return SkinComponents((x, y, w, h), 0, None, None)
    # BBDT (Grana et al. 2010) rather than the default Spaghetti (Bolelli et al. 2019): the same
    # 2x2-block scan and union-find (a component's label = the order of its first block), so the
    # same labels and stats (tested), at ~2/3 of the time with stats on these crops.
    n_lab, labels, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(
        np.ascontiguousarray(m[y:y + h, x:x + w]), 8, cv2.CV_32S, cv2.CCL_BBDT)
    return SkinComponents((x, y, w, h), n_lab, labels, stats)


def _fill_holes(mask: np.ndarray) -> np.ndarray:
    """The region with its holes filled: eyes, mouth, highlights and glasses inside a face (or
    a watch on a wrist) are part of the body part; P_i is the outer perimeter."""
    m = cv2.copyMakeBorder(as_u8(mask), 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    filled = np.zeros_like(m)
    cv2.drawContours(filled, contours, -1, 1, thickness=cv2.FILLED)
    return filled[1:-1, 1:-1].view(bool)  # (0/1 bytes: the same mask as > 0, no pass)


def _region_depth(depth_crop: np.ndarray, mask_crop: np.ndarray, fallback_m: float) -> float:
    d = depth_crop[mask_crop]
    d = d[d > 0]
    if d.size:
        return float(np_median(d))
    return float(fallback_m)


def classify_skin_regions(skin_mask: np.ndarray, depth_m: np.ndarray, intrinsics: CameraIntrinsics, *,
                          config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG,
                          fallback_depth_m: float = 2.0,
                          components: SkinComponents | None = None) -> SkinRegions:
    """Connected skin regions (8-connected) with Table I parameters and cases.

    Args:
        skin_mask: (H, W) bool skin map (detect_skin).
        depth_m: (H, W) float32 metres, 0 = no reading.
        fallback_depth_m: depth used for a region with no depth reading at all.
        components: skin_components(skin_mask), when the caller has them already.
    Returns:
        SkinRegions: mask = the skin map without noise regions; regions sorted by size, noise
        regions last (only the largest few kept).
    """
    H, W = skin_mask.shape
    comps = skin_components(skin_mask) if components is None else components
    x, y, w, h = comps.box
    if w == 0:
        return SkinRegions(np.zeros((H, W), bool), ())
    dcrop = depth_m[y:y + h, x:x + w]
    n_lab, labels, stats = comps.n_labels, comps.labels, comps.stats
    kept, noise = [], []
    clean = np.zeros((H, W), bool)
    # Below the noise size even at the far end of the range (4 m): noise, no need to measure.
    min_px = config.table_i.noise_area_m2 * intrinsics.fx * intrinsics.fy / config.foreground.max_depth_m ** 2
    for k in range(1, n_lab):
        bx, by, bw, bh, area = (int(v) for v in stats[k])
        if area < min_px:
            continue
        sub = _fill_holes(labels[by:by + bh, bx:bx + bw] == k)
        z = _region_depth(dcrop[by:by + bh, bx:bx + bw], sub, fallback_depth_m)
        n_px, perim, ecc = region_shape(sub)
        case = table_i_case(n_px, perim, ecc, z, intrinsics, config.table_i)
        entry = (n_px, perim, ecc, z, (x + bx, y + by, bw, bh), sub, case)
        (noise if case == "noise" else kept).append(entry)
    kept.sort(key=lambda t: -t[0])
    noise.sort(key=lambda t: -t[0])
    regions = []
    for n_px, perim, ecc, z, (gx, gy, bw, bh), sub, case in kept + noise[:MAX_NOISE_REGIONS_KEPT]:
        m = np.zeros((H, W), bool)
        m[gy:gy + bh, gx:gx + bw] = sub
        if case != "noise":
            clean[gy:gy + bh, gx:gx + bw] |= sub
        regions.append(SkinRegion(m, n_px, perim, ecc, z, Box(gx, gy, gx + bw, gy + bh), case))
    return SkinRegions(clean, tuple(regions))
