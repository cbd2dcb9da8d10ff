"""Paper II-F: iterative moment fit of each part's 3D points and the seven-ellipsoid reverse-tree model.

The fit follows Cheung et al. (2000) [17] — mean and covariance of the points, an ellipsoid from
them, re-fit on the points inside the current ellipsoid until the set is stable — adapted to a
depth camera, which sees only the front half of each part's surface, sampled uniformly over the
part's image (one point per pixel). For that sampling the moments have a closed form (ours,
derived by mapping the ellipsoid to the unit sphere, where the visible cap sampled uniformly over
its projected disc has lateral variance 1/4, depth variance 1/18 and mean depth 2/3 in front of
the centre):

    lateral block   Q_pp = 4 C_pp, cross terms Q_pv = 4 C_pv (exact, depth noise free)
    depth extent    d^2 = 18 (C_vv - C_pv' C_pp^-1 C_pv - sigma_noise^2)
    depth term      Q_vv = d^2 + 4 C_pv' C_pp^-1 C_pv
    centre          c = mean + (2/3) d v

where C is the points' covariance in a frame whose third axis v is the line of sight through
their mean and Q = R diag(r^2) R'. (A solid ellipsoid's moments, as used by [17] on voxels,
would give r = sqrt(5) sigma; a front surface seen per pixel gives r = 2 sigma laterally.)
The depth extent d is the one quantity the camera measures poorly (a few centimetres of sensor
noise at 3 m); when it is implausible it is replaced from anthropometry (DEPTH_RATIO below), as
the depth extent of a section of that depth/breadth ratio turned as the measured slope C_pv says
(section_depth2; the projected breadth times the ratio under-read turned trunks' yaws).
A trunk facing the camera takes its centre from that anthropometric depth even where its depth
extent is measured (EllipsoidConfig.anthropometric_centre_parts): the grazing rims that carry the
measured extent are the pixels a depth camera and the segmentation lose first.
Beyond max_points_per_part a trunk's points are block means, each weighted by its pixels
(block_points), so the sampling stays one point per pixel in effect.
Where arms in front hide most of the lower trunk's flanks (hands clasped in front of the belly),
the cap moments' assumption of a whole visible front fails: the section is then as broad as its
widest measured rows, and its centre lies behind each visible point by that section's front
surface there (EllipsoidConfig.hidden_flank_share; section_geometry).
The trunks' yaw about the vertical is the mean of their thin axis and their front-surface
profile (trunk_facing; EllipsoidConfig.facing_profile_weight): the moments alone turn a
trunk by degrees wherever its surface is not an ellipsoid's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import cv2
import numpy as np

from kinect_io.body import MODEL_PARTS, PART_LABELS, Ellipsoid, PartLabel
from kinect_io.frames import CameraIntrinsics
from woz_console.perception.part_points import _PartCrop, clip_symmetric, hidden_flank_breadth
from woz_console.perception.section_geometry import hidden_flank_centre, hidden_flank_quadric, section_depth2
from woz_console.perception.trunk_facing import (FacingConfig, FacingFailure, facing_normal, front_profile_yaw,
                                                 rotate_about_vertical, trunk_yaw_deg)
from woz_console.perception.types import EllipsoidModel


@dataclass(frozen=True)
class FitFailure:
    """An ellipsoid could not be fitted (falsy); reason says why."""

    reason: str

    def __bool__(self) -> bool:
        return False


@dataclass(frozen=True, eq=False)
class NotedEllipsoid(Ellipsoid):
    """A fitted ellipsoid with a note on how one of its features was measured (nisa_features puts it in the feature's reason)."""

    note: str = ""


# Anthropometric depth/breadth ratios of each part's cross-section, used when the measured
# depth extent is implausible or unmeasurable. Trunks: ANSUR II (Gordon et al. 2014) mean
# chest depth / chest breadth ~ 0.25 / 0.33 m ~ 0.75 and waist depth / waist breadth
# ~ 0.24 / 0.31 m ~ 0.78; head: head breadth / head length 0.155 / 0.195 ~ 0.8 (inverted as
# depth = length here: depth/breadth ~ 1.25); limbs: near-circular cross-sections ~ 1.0.
DEPTH_RATIO: Mapping[str, float] = {
    "head": 1.25, "upper_trunk": 0.75, "lower_trunk": 0.78,
    "left_upper_arm": 1.0, "right_upper_arm": 1.0, "left_lower_arm": 1.0, "right_lower_arm": 1.0,
}
PART_SHAPES: Mapping[str, str] = {"head": "ellipsoid", "upper_trunk": "cylinder", "lower_trunk": "cylinder",
                                  "left_upper_arm": "ellipsoid", "right_upper_arm": "ellipsoid",
                                  "left_lower_arm": "ellipsoid", "right_lower_arm": "ellipsoid"}
# Plausible range of measured depth extent / smaller lateral semi-axis before it is replaced.
DEPTH_RATIO_RANGE: tuple[float, float] = (0.4, 2.5)

# Default semi-axes (long, middle, short) in metres when a part was never seen: half of ANSUR II
# / Drillis & Contini (1966) segment sizes for an adult of ~1.7 m (head height 0.23, breadth
# 0.155; upper trunk (shoulder-waist) 0.45 x chest breadth 0.33 x depth 0.25; lower trunk
# 0.2 x 0.31 x 0.24; upper arm 0.186 H = 0.32 x 0.09; lower arm + hand 0.254 H = 0.43 x 0.07).
DEFAULT_RADII_M: Mapping[str, tuple[float, float, float]] = {
    "head": (0.115, 0.098, 0.078), "upper_trunk": (0.225, 0.165, 0.125),
    "lower_trunk": (0.155, 0.12, 0.10),
    "left_upper_arm": (0.16, 0.045, 0.045), "right_upper_arm": (0.16, 0.045, 0.045),
    "left_lower_arm": (0.215, 0.035, 0.035), "right_lower_arm": (0.215, 0.035, 0.035),
}

# Parts that can cover each rigid part from the camera (the arms in front of the trunks, a hand
# in front of the face): their enclosed pixels are filled before the moments (fill_occlusions).
_ARMS = tuple(int(PART_LABELS[n]) for n in ("left_upper_arm", "right_upper_arm", "left_lower_arm",
                                             "right_lower_arm"))
OCCLUDERS: Mapping[str, tuple[int, ...]] = {"upper_trunk": _ARMS, "lower_trunk": _ARMS,
                                            "head": _ARMS[2:]}

# Paper II-F: the reverse tree. Head and lower arms are the base; the upper trunk hangs under
# the head, the lower trunk under the upper trunk, each upper arm between its lower arm's
# elbow end and the shoulder. Fitting and estimation run in this order.
TREE_ORDER: tuple[str, ...] = ("head", "left_lower_arm", "right_lower_arm", "upper_trunk",
                               "lower_trunk", "left_upper_arm", "right_upper_arm")
TREE_PARENTS: Mapping[str, tuple[str, ...]] = {
    "head": (), "left_lower_arm": (), "right_lower_arm": (),
    "upper_trunk": ("head",), "lower_trunk": ("upper_trunk",),
    "left_upper_arm": ("left_lower_arm", "upper_trunk"),
    "right_upper_arm": ("right_lower_arm", "upper_trunk"),
}


@dataclass(frozen=True)
class EllipsoidConfig:
    """Fitting options (ours; [17] gives none for depth data)."""

    min_points: int = 25  # fewer = FitFailure("too few points")
    max_points_per_part: int = 1500  # pixel-lattice subsample (speed); ~1500 keeps 3.5 m noise averaged
    max_iterations: int = 8
    # stable = fewer than this share of the points changed sides of the gate
    stable_fraction: float = 0.002
    # keep points whose normalised radius |Q^-1/2 (p - c)| <= gate: visible-surface points lie
    # at ~1, noise spreads them; outliers (mixed pixels, mislabelled neighbours) lie beyond.
    gate: float = 1.3
    # corners of a cylinder's surface lie at normalised radius sqrt(2)
    gate_cylinder: float = 1.6
    # The surface model of each part's moments: trunks and limbs are closer to elliptic
    # cylinders (cross-sections constant along the body axis) than to ellipsoids; the head is
    # an ellipsoid. The fitted ellipsoid has the cylinder's semi-axes.
    shapes: Mapping[str, str] = field(default_factory=lambda: dict(PART_SHAPES))
    # subtract the depth noise variance estimated from the part's own pixels (see depth_noise_var)
    correct_noise: bool = True
    depth_ratio: Mapping[str, float] = field(default_factory=lambda: dict(DEPTH_RATIO))
    depth_ratio_range: tuple[float, float] = DEPTH_RATIO_RANGE
    # Parts whose cross-section is horizontal (the trunks stand on the vertical): with up_cam
    # given, their depth ratio is taken against the breadth across the vertical, not the
    # smaller lateral extent (for the short, wide lower trunk that is its height: a fallback
    # depth of 0.78 x its half-height put its centre ~5 cm too near, leaning every pose back).
    vertical_parts: tuple[str, ...] = ("upper_trunk", "lower_trunk")
    # Per-part plausible depth/breadth range (else depth_ratio_range). Trunks: ANSUR II
    # (Gordon et al. 2014) chest depth / chest breadth 5th-95th percentile ~ 0.65-0.95, waist
    # depth / waist breadth ~ 0.6-1.0; measured ratios beyond come from arms or mixed pixels
    # behind the trunk's sides, and are replaced by depth_ratio.
    depth_ratio_ranges: Mapping[str, tuple[float, float]] = field(
        default_factory=lambda: {"upper_trunk": (0.5, 1.0), "lower_trunk": (0.5, 1.05)})
    # Parts whose depth extent is never measured, always depth_ratio x breadth: the lower trunk
    # is a band only 0.08 H tall (waist 0.61 H to hips 0.53 H), ~20 image rows at 3 m, where
    # Kinect depth is quantised in ~3 cm steps; its measured depth scattered its yaw
    # (/tmp diagnostic, oracle labels, seeds 2,3,6,9,11: lower-trunk agreement 87 % measured,
    # 93 % from the ratio; paper segmentation 65 -> 73 %, lean 85 -> 88 %).
    anthropometric_depth_parts: tuple[str, ...] = ("lower_trunk",)
    # Parts whose CENTRE lies behind their visible points by the anthropometric depth (depth_ratio x
    # the measured breadth, turned as the slope says: section_depth2) while their quadric (shape,
    # yaw) keeps the measured depth extent, when they face the camera within facing.max_yaw_deg.
    # Facing the camera, a trunk's measured depth extent lies in its grazing rims: the pixels a
    # depth camera loses first (mixed and dropped readings at grazing incidence: Khoshelham &
    # Elberink 2012) and the ones the paper's segmentation gives to the arms hanging beside the
    # chest (~7 % of the upper trunk's pixels, 4.4-4.7 cm behind its mean, on tuning seed 3's
    # start poses). The measured extent then under-reads, the centre sits too near and the lean
    # through the two centres reads forward (the lower trunk's centre, anthropometric_depth_parts,
    # has no such error): +2.8..+4.5 deg on upright start poses. Turned past that range a flank
    # faces the camera and the measured extent stands (the section model over-reads a turned
    # chest: -2.1 deg mean on 74 frames at 25-38 deg).
    # Measured (/tmp/fit8/lean.py: upright holds, oracle labels, the true vertical, tuning seeds
    # 3,5,7,11,12,17,23, 2 frames a hold, 296 frames): pitch error +0.95 +- 2.06 -> -0.01 +- 1.96
    # deg; with the paper's labels (/tmp/fit8/replay.py, --quick seeds 3 and 5): start poses
    # +4.52 -> +3.20 deg, other upright holds +3.19 -> +2.82 (the rest: the label's breadth is
    # cut too, so the anthropometric depth under-reads a little). Oracle labels, all holds of seed
    # 3 (err.py, 108 frames): +0.52 +- 1.89 -> -0.01 +- 1.82, no class changed. () = the
    # measured depth everywhere.
    anthropometric_centre_parts: tuple[str, ...] = ("upper_trunk",)
    # Hidden flanks (part_points.hidden_flank_breadth): when at least this share of such a part's
    # rows has an end hidden by an arm in front (hands clasped in front of the belly, hands on
    # the hips), its visible pixels are only the middle of its front surface: their lateral
    # spread under-reads its breadth (so its anthropometric depth), and their mean lies nearer
    # than a whole front's (the cap moments' mu_w). The centre is then placed behind each visible
    # point by the depth of the section's front surface at that point's lateral offset, for a
    # section as broad as the given percentile of its rows' measured widths (a row's extent
    # between its outermost own pixels is a lower bound of the section's width there), of the
    # anthropometric depth ratio and turned as its measured slope says (hidden_flank_centre).
    # Only when the visible spread is also narrower than those rows by more than a whole band's
    # own variation: its lateral RMS x sqrt 3 (the moments' half-breadth) over the widest rows
    # is ~0.9 for a band from waist to hips (ANSUR II waist / hip breadth ~ 0.31 / 0.36; measured
    # 0.89-0.94 on fully visible lower trunks, oracle labels, tuning seeds 1-3; hands on the hips,
    # which hide the flanks' edges only, 0.87-0.88; hands clasped in front 0.73-0.86).
    # Ours: a half of the rows, the share past which the visible spread is more hidden than seen;
    # the 90th percentile, the widest rows without one stray row; 0.85, below a whole band's
    # spread. None = off.
    hidden_flank_share: float | None = 0.5
    hidden_flank_percentile: float = 90.0
    hidden_flank_spread_max: float = 0.85
    # With hidden flanks, the ellipsoid's shape (so the lower trunk's yaw) is also that of a
    # section of the measured breadth (hidden_flank_quadric), not of the visible middle's spread.
    hidden_flank_section: bool = True
    # Clip the trunks' rows symmetric about their midline where an arm hides one end (clip_symmetric).
    symmetric_trunks: bool = True
    # docs/nisa_definitions.md: a trunk's yaw is "the normal of its frontal plane, e.g. from the
    # ellipsoid's thin axis or the shoulder / hip line". The trunks' thin axes are turned about
    # the vertical to the weighted mean of their own yaw and the front-profile yaw of
    # trunk_facing (a second, largely independent measurement of the same frontal plane: slice
    # by slice, between the trunk's own contour points); the radii and centre stay the moment
    # fit's. Weight of the profile; 0 = moments only. Ours: equal weights (/tmp diagnostic,
    # oracle labels, one frame per hold; tuning seeds 1-5, 150 holds: trunk class agreement
    # upper 86.0 -> 91.3 %, lower 84.0 -> 91.3 %, level 85.3 -> 88.7 %; confirmed on seeds 6,
    # 8-12, 180 holds not used while developing: upper 86.1 -> 91.7 %, lower 91.7 -> 92.8 %,
    # level 85.6 -> 87.8 %; weights 0.3-0.7 within 3 points; the profile alone is worse on the
    # short lower trunk).
    facing_profile_weight: float = 0.5
    facing: FacingConfig = field(default_factory=FacingConfig)
    # Parts whose points beyond max_points_per_part are the means of image-anchored s x s pixel
    # blocks (each weighted by its pixel count; block_points) instead of every s-th pixel: a
    # lattice keeps or drops a silhouette's edge columns depending on where the grid falls (the
    # same for every frame of a still pose, so the median of a hold's fits keeps the error), and
    # those columns are where a turned trunk's surface curves away, which carries its yaw (a
    # cylinder turned 35 deg at 2 m read 29.5 deg from all pixels, 24.5 on the lattice). Block
    # means use every pixel at about the lattice's cost. Oracle labels, /tmp diagnostic, tuning
    # seeds 1-3 (108 holds x 5 frames): upper-trunk yaw sd within a hold 1.67 -> 1.03 deg, holds
    # whose median upper yaw is off by > 3 deg 23 -> 19 %, level over all frames 87.2 -> 89.1 %
    # (every pixel: 88.5 %); seed 12, not used to choose it, with FacingConfig.min_rows = 3:
    # upper yaw sd per hold 4.32 -> 3.53 deg, level over all frames 83.9 -> 90.8 %. evaluate.py
    # --oracle-only --poses 30 (one pooled pose per hold): seeds 3 and 12 lose one hold each
    # (91.7 -> 88.9 %; a yaw 0.1 deg past the 3 deg threshold, a 3.5 m hold whose lattice fits
    # scattered -19..+12 deg and now +2..+7), seed 9 unchanged (97.2 %). () = the lattice.
    block_parts: tuple[str, ...] = ("upper_trunk", "lower_trunk")
    # Too little of a lower trunk visible to measure its yaw: arms in front hide an end of at
    # least pelvis_yaw_min_share of its rows (grasping the other elbow, hands clasped in front), so
    # where its visible window lies on the section is unknown, and no row bounded by its own
    # contour gave a front profile. Its moments then read the window's place on a curved front
    # as a turn: a window off the midline by m turns the yaw by ~m / ((1 - ratio^2) rho), ~7 deg
    # per cm for a waist (front radius rho = a^2 / b ~ 0.19 m, ratio 0.78); tuning seed 23 hold 1
    # (grasp, 2.6 m): 445 px below the forearms, -22..-24 deg for 0.3. The pelvis turns the lower
    # trunk (the lower trunk is the band from the waist to the hips, paper II-F): the lower body's
    # top pelvis_band_m (from the hip joints down: hip height 0.53 H to 0.47 H for H >= 1.6 m,
    # Drillis & Contini 1966) is measured by the same front profile (trunk_facing: rows bounded
    # by its own silhouette), and the lower trunk is turned to that yaw when most of the band's
    # rows measured it (pelvis_min_row_share: hands on the hips that hide the band's ends too
    # leave it as ill-conditioned as the trunk above; tuning seed 12 hold 4, hands on hips at
    # 3.1 m, a lower trunk turned 39.7 deg: 9 of its 17 rows read 11.8); else its moments stand.
    # Measured against 5cb6e3a: evaluate --oracle-only --poses 30, tuning seeds 3 / 5 / 11: level
    # 88.9 -> 91.7 / 97.1 -> 100 / 94.3 -> 97.1 % (a hands-on-hips and two hands-clasped holds right,
    # none lost); --quick paper rows: seed 23 91.7 -> 100 %, seeds 3, 7, 12 unchanged. () = off.
    pelvis_yaw_parts: tuple[str, ...] = ("lower_trunk",)
    pelvis_yaw_min_share: float = 0.5
    pelvis_band_m: float = 0.10
    pelvis_min_row_share: float = 0.6

    def __post_init__(self) -> None:
        if isinstance(self.facing, Mapping):  # a TOML table [ellipsoids.facing]
            from woz_console.perception.classification_config import config_from_mapping
            object.__setattr__(self, "facing", config_from_mapping(FacingConfig, self.facing,
                                                                   origin="[ellipsoids] facing"))


def fit_ellipsoid(points_cam_m: np.ndarray, *, noise_var_m2: float = 0.0, part: str = "",
                  config: EllipsoidConfig = EllipsoidConfig(),
                  up_cam: np.ndarray | None = None,
                  counts: np.ndarray | None = None,
                  section_half_breadth_m: float | None = None) -> Ellipsoid | FitFailure:
    """Fit one part's visible-surface points with the iterative moment method.

    Args:
        points_cam_m: (N, 3) points in the camera frame, metres, one per pixel of the part.
        noise_var_m2: variance of the depth noise along the line of sight (m^2).
        part: the part's name (selects the anthropometric depth ratio).
        up_cam: the vertical; for config.vertical_parts the depth ratio is checked against
            the breadth across it (without it, against the smaller lateral extent).
        counts: (N,) pixels each point stands for (block_points' block means; default one
            each): its weight, and its depth noise is noise_var_m2 / count.
        section_half_breadth_m: for config.anthropometric_depth_parts, the section's measured
            half-breadth when its flanks are hidden (EllipsoidConfig.hidden_flank_share): the
            centre is placed behind the visible points by that section's front surface.
    Returns:
        The ellipsoid (axes ordered by decreasing radius, R right-handed) or a FitFailure.
    """
    pts = np.asarray(points_cam_m, dtype=np.float64).reshape(-1, 3)
    good = np.isfinite(pts).all(axis=1) & (pts[:, 2] > 0)
    pts = pts[good]
    n_px = None if counts is None else np.asarray(counts, np.float64)[good]
    if len(pts) < config.min_points:
        return FitFailure(f"too few points ({len(pts)} < {config.min_points})")
    keep = np.ones(len(pts), dtype=bool)
    result: tuple[np.ndarray, np.ndarray, np.ndarray] | FitFailure = FitFailure("no iteration")
    for _ in range(config.max_iterations):
        if keep.sum() < config.min_points:
            break
        used = keep
        result = _moment_fit(pts[keep], noise_var_m2, part, config, up_cam,
                             None if n_px is None else n_px[keep])
        if isinstance(result, FitFailure):
            return result
        center, Q, _ = result
        diff = pts - center
        s2 = ((diff @ np.linalg.inv(Q)) * diff).sum(axis=1)
        gate = config.gate_cylinder if config.shapes.get(part, "ellipsoid") == "cylinder" else config.gate
        new_keep = s2 <= gate ** 2
        changed = int(np.count_nonzero(new_keep != keep))
        keep = new_keep
        if changed <= config.stable_fraction * len(pts):
            break
    if isinstance(result, FitFailure):
        return result
    if (part in config.anthropometric_centre_parts and part not in config.anthropometric_depth_parts
            and up_cam is not None and _faces_camera(result[0], result[1], up_cam, config.facing.max_yaw_deg)):
        # the centre behind the points by the anthropometric depth (the gate above used the
        # measured one: the same point set and quadric as without this)
        result = (result[2], result[1], result[2])
    if section_half_breadth_m is not None:
        # the hidden-flank centre once, on the points the moments settled on (the gate above
        # tests each point against the moments' own centre and quadric, which agree)
        result = _moment_fit(pts[used], noise_var_m2, part, config, up_cam,
                             None if n_px is None else n_px[used], section_half_breadth_m)
        if isinstance(result, FitFailure):
            return result
    center, Q, _ = result
    return _ellipsoid_from_quadric(center, Q)


def _faces_camera(center: np.ndarray, Q: np.ndarray, up_cam: np.ndarray, max_yaw_deg: float) -> bool:
    """Whether a trunk fit (centre, quadric) is turned from the line of sight by at most max_yaw_deg."""
    e = _ellipsoid_from_quadric(center, Q)
    up = np.asarray(up_cam, float)
    return abs(trunk_yaw_deg(facing_normal(e, up)[0], e.center_m, up)) <= max_yaw_deg


def _cap_moments(h: float, shape: str = "ellipsoid") -> tuple[float, float, float]:
    """(lateral variance, depth mean, depth variance) of the unit shape's visible front surface.

    The visible part ends at the contour, h = r / D in front of the centre (h = 0 for an
    orthographic view). "ellipsoid": the unit sphere's cap, points uniform over the projected
    disc: lateral variance (1 - h^2) / 4, depth w = sqrt(1 - rho^2) with w^2 uniform on
    [h^2, 1]. "cylinder": a unit circular cylinder seen side-on (axis across the line of sight),
    points uniform over the projected rectangle: lateral x uniform on [-a, a], a = sqrt(1 - h^2),
    depth w = sqrt(1 - x^2). Elliptic shapes are affine images of these, so the same constants hold.
    """
    if shape == "cylinder":
        a = float(np.sqrt(1.0 - h * h))
        kappa = a * a / 3.0
        mu_w = (a * h + float(np.arcsin(a))) / (2.0 * a)
        var_w = 1.0 - a * a / 3.0 - mu_w * mu_w
        return kappa, mu_w, var_w
    kappa = (1.0 - h * h) / 4.0
    mu_w = (2.0 / 3.0) * (1.0 - h ** 3) / (1.0 - h * h)
    var_w = (1.0 + h * h) / 2.0 - mu_w * mu_w
    return kappa, mu_w, var_w


def _moment_fit(pts: np.ndarray, noise_var_m2: float, part: str, config: EllipsoidConfig,
                up_cam: np.ndarray | None = None,
                counts: np.ndarray | None = None,
                section_half_breadth_m: float | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | FitFailure:
    """(centre, quadric Q, the centre by the anthropometric depth) of the points, or a FitFailure.

    The third is the centre for config.anthropometric_centre_parts (behind the points' mean by
    the depth of a section of the anthropometric ratio at the measured breadth, turned as the
    slope says); for other parts it is the centre.
    """
    # A pixel covers an area ~ z^2 of the surface's projection: weighting by z^2 makes the
    # perspective samples uniform over the projected disc, as the cap moments assume.
    weights = pts[:, 2] ** 2 if counts is None else counts * pts[:, 2] ** 2
    weights = weights / weights.sum()
    if counts is not None:
        # a block mean of n pixels carries 1/n of a pixel's depth noise
        noise_var_m2 = noise_var_m2 * float(weights @ (1.0 / counts))
    mean = weights @ pts
    v = mean / np.linalg.norm(mean)
    W = _view_basis(v)
    local = (pts - mean) @ W  # columns: lateral a, lateral b, along the line of sight
    C = (local * weights[:, None]).T @ local
    Cpp, Cpv, Cvv = C[:2, :2], C[:2, 2], C[2, 2]
    lat_eig = np.linalg.eigvalsh(Cpp)
    if lat_eig[0] <= 1e-10:
        return FitFailure("degenerate points (a line or a single pixel column)")
    explained = float(Cpv @ np.linalg.inv(Cpp) @ Cpv)
    noise = noise_var_m2 if config.correct_noise else 0.0
    resid = Cvv - explained - noise  # depth variance not explained by the lateral position
    lo, hi = config.depth_ratio_ranges.get(part, config.depth_ratio_range)
    shape = config.shapes.get(part, "ellipsoid")
    breadth_var = float(lat_eig[0])
    across = np.linalg.eigh(Cpp)[1][:, 0]
    if up_cam is not None and part in config.vertical_parts:
        # the breadth across the vertical, in the view plane
        u = W[:, :2].T @ np.asarray(up_cam, float)
        if np.linalg.norm(u) > 1e-3:
            across = np.array([-u[1], u[0]]) / np.linalg.norm(u)
            breadth_var = float(across @ Cpp @ across)
    # the depth's slope against the across direction (the section's turn, see section_depth2)
    slope = float(across @ Cpv) / breadth_var
    h = 0.0
    for _ in range(4):  # perspective: the cap ends at h = d / distance in front of the centre
        kappa, mu_w, var_w = _cap_moments(h, shape)
        r_lat_min = float(np.sqrt(breadth_var / kappa))
        depth2 = resid / var_w
        if part in config.anthropometric_depth_parts:
            # never measured: the depth of a section of the anthropometric ratio, turned as its slope says
            depth2 = section_depth2(r_lat_min ** 2, slope, config.depth_ratio.get(part, 1.0))
        elif not (lo * r_lat_min) ** 2 <= depth2 <= (hi * r_lat_min) ** 2:
            # implausible (an arm or mixed pixels behind one side): the slope is suspect as well, so
            # the ratio x the projected breadth, which does not turn the section further (the
            # turned section's depth read upper trunks with an arm across them 20-25 deg too far
            # turned: /tmp diagnostic, oracle labels, tuning seeds 1-3)
            depth2 = (config.depth_ratio.get(part, 1.0) * r_lat_min) ** 2
        d = float(np.sqrt(depth2))
        dist = float(np.linalg.norm(mean)) + mu_w * d
        h_new = min(d / dist, 0.5)
        if abs(h_new - h) < 1e-4:
            break
        h = h_new
    Q_local = np.empty((3, 3))
    Q_local[:2, :2] = Cpp / kappa
    Q_local[:2, 2] = Q_local[2, :2] = Cpv / kappa
    Q_local[2, 2] = depth2 + explained / kappa
    Q = W @ Q_local @ W.T
    center = mean + mu_w * d * v
    anthro_center = center
    if part in config.anthropometric_centre_parts and part not in config.anthropometric_depth_parts:
        d_anthro = float(np.sqrt(section_depth2(r_lat_min ** 2, slope, config.depth_ratio.get(part, 1.0))))
        anthro_center = mean + mu_w * d_anthro * v
    if (section_half_breadth_m is not None and part in config.anthropometric_depth_parts
            and r_lat_min < config.hidden_flank_spread_max * section_half_breadth_m):
        ratio = config.depth_ratio.get(part, 1.0)
        if config.hidden_flank_section:
            Q = W @ hidden_flank_quadric(Cpp / kappa, Cpv / kappa, across, slope, section_half_breadth_m,
                                          ratio) @ W.T
        behind = hidden_flank_centre(local, weights, across, slope, section_half_breadth_m, ratio)
        center = mean + behind * v
        anthro_center = center
    return center, Q, anthro_center


def _view_basis(v: np.ndarray) -> np.ndarray:
    """Orthonormal columns (e1, e2, v): e1 roughly camera x, e2 roughly camera y."""
    e1 = np.array([v[2], 0.0, -v[0]])  # (0, 1, 0) x v, written out (np.cross is slow on 3-vectors)
    e1 /= np.sqrt(e1 @ e1)
    e2 = np.array([v[1] * e1[2] - v[2] * e1[1], v[2] * e1[0] - v[0] * e1[2], v[0] * e1[1] - v[1] * e1[0]])
    return np.stack([e1, e2, v], axis=1)


def _ellipsoid_from_quadric(center: np.ndarray, Q: np.ndarray, *, estimated: bool = False) -> Ellipsoid:
    evals, evecs = np.linalg.eigh(0.5 * (Q + Q.T))
    order = np.argsort(evals)[::-1]
    radii = np.sqrt(np.clip(evals[order], 1e-12, None))
    R = evecs[:, order]
    if np.linalg.det(R) < 0:
        R[:, 2] *= -1.0
    return Ellipsoid(center, radii, R, estimated)


def fit_parts(depth_m: np.ndarray, labels: np.ndarray, intrinsics: CameraIntrinsics, *,
              config: EllipsoidConfig = EllipsoidConfig(), up_cam: np.ndarray | None = None
              ) -> tuple[dict[str, Ellipsoid | FitFailure], dict[str, np.ndarray]]:
    """Fit every model part of a label image (no estimation of missing ones); up_cam: see fit_ellipsoid.

    Returns (part -> Ellipsoid or FitFailure, part -> the (N, 3) points it was fitted to).
    """
    fits: dict[str, Ellipsoid | FitFailure] = {}
    points: dict[str, np.ndarray] = {}
    hidden_share: dict[str, float] = {}  # per trunk, the share of its rows with an end hidden by an arm
    midline = _trunk_midline_px(labels) if config.symmetric_trunks else None
    occluders_full: dict[tuple[int, ...], np.ndarray] = {}
    for name in MODEL_PARTS:
        label = int(PART_LABELS[name])
        fill_from = OCCLUDERS.get(name, ())
        crop = _PartCrop.of(depth_m, labels, label, fill_from)
        if crop is None:
            pts, counts = np.zeros((0, 3)), None
        else:
            mask = crop.mask
            if fill_from and midline is not None and name in config.vertical_parts:
                if fill_from not in occluders_full:
                    occluders_full[fill_from] = np.isin(labels, fill_from)
                clipped = clip_symmetric(mask, occluders_full[fill_from], (crop.x, crop.y), midline)
                if not np.array_equal(clipped, mask):
                    mask = clipped
            pts, counts = _points(crop, mask, intrinsics, config, name)
        section_hb = None
        if crop is not None and fill_from and name in config.anthropometric_depth_parts \
                and config.hidden_flank_share is not None:
            share, hb = hidden_flank_breadth(crop, labels, fill_from, depth_m, intrinsics.fx,
                                             behind_m=config.facing.occluder_behind_m,
                                             percentile=config.hidden_flank_percentile,
                                             min_share=config.hidden_flank_share)
            hidden_share[name] = share
            if share >= config.hidden_flank_share and hb > 0:
                section_hb = hb
        noise = 0.0
        if config.correct_noise and len(pts):
            # from the part's own pixels (filled ones are interpolated, noise free)
            noise = crop.noise_var_m2(depth_m)
        fit = fit_ellipsoid(pts, noise_var_m2=noise, part=name, config=config, up_cam=up_cam, counts=counts,
                            section_half_breadth_m=section_hb)
        if midline is not None and name in config.vertical_parts and crop is not None and mask is not crop.mask:
            # The clipped slice gives the orientation; its centre would sit too near (a slice
            # narrower than the trunk shows less of its depth), so the centre is the full fit's.
            # (Where no row was clipped the two fits are the same: not repeated.)
            full_pts, full_counts = _points(crop, crop.mask, intrinsics, config, name)
            full = fit_ellipsoid(full_pts, noise_var_m2=noise, part=name, config=config, up_cam=up_cam,
                                 counts=full_counts, section_half_breadth_m=section_hb)
            if isinstance(full, Ellipsoid) and isinstance(fit, Ellipsoid):
                fit = Ellipsoid(full.center_m, fit.radii_m, fit.R, fit.estimated)
            elif isinstance(full, Ellipsoid):
                fit = full
            pts = full_pts
        fits[name] = fit
        points[name] = pts
    if config.facing_profile_weight > 0 and up_cam is not None:
        up = np.asarray(up_cam, float)
        axis = _trunk_axis_px(fits, up, intrinsics)
        for name in config.vertical_parts:
            if isinstance(fits.get(name), Ellipsoid):
                fits[name], profiled = _with_profile_yaw(fits[name], depth_m, labels, int(PART_LABELS[name]),
                                                         intrinsics, up, name, config, axis)
                if (not profiled and name in config.pelvis_yaw_parts
                        and hidden_share.get(name, 0.0) >= config.pelvis_yaw_min_share):
                    fits[name] = _with_pelvis_yaw(fits[name], depth_m, labels, intrinsics, up, name, config)
    return fits, points


def _points(crop: _PartCrop, mask: np.ndarray, intrinsics: CameraIntrinsics, config: EllipsoidConfig,
            name: str) -> tuple[np.ndarray, np.ndarray | None]:
    """A part's points and the pixels each stands for: block means for config.block_parts, else the lattice."""
    if name in config.block_parts:
        return block_points(crop.depth_m, mask, (crop.x, crop.y), intrinsics, config.max_points_per_part)
    return crop.points(mask, intrinsics, config.max_points_per_part), None


def block_points(depth_m: np.ndarray, mask: np.ndarray, origin: tuple[int, int], intrinsics: CameraIntrinsics,
                 max_points: int) -> tuple[np.ndarray, np.ndarray | None]:
    """((M, 3) points_cam_m, (M,) pixel counts): mask's pixels, as the 3D means of s x s pixel blocks when they are more than max_points.

    The blocks tile the image from its origin (s = ceil(sqrt(n / max_points))), so the result
    does not depend on the crop; each block's mean is its pixels' exact 3D centroid (the
    backprojection is linear in u z, v z and z). A block cut by the silhouette stands for the
    pixels it holds (its count), so edge columns count as much as with every pixel.
    depth_m, mask: the part's crop at image offset origin (x, y). counts None: one per pixel.
    """
    n = int(np.count_nonzero(mask))
    x0, y0 = origin
    if n <= max_points:
        vs, us = np.nonzero(mask)
        return intrinsics.backproject(us + x0, vs + y0, depth_m[vs, us]), None
    s = int(np.ceil(np.sqrt(n / max_points)))
    # the crop padded to whole blocks of the image's tiling; per block: pixels, sum z, u z, v z
    h, w = mask.shape
    ph, pw = y0 % s, x0 % s
    nr, nc = -(-(h + ph) // s), -(-(w + pw) // s)
    # 4 channels (pixel, z, u z, v z); cv2's area resampling by a whole factor is the block mean
    stack = np.zeros((nr * s, nc * s, 4), np.float32)
    z = np.where(mask, depth_m, 0.0).astype(np.float32)
    stack[ph:ph + h, pw:pw + w, 0] = mask
    stack[ph:ph + h, pw:pw + w, 1] = z
    stack[ph:ph + h, pw:pw + w, 2] = z * np.arange(x0, x0 + w, dtype=np.float32)[None, :]
    stack[ph:ph + h, pw:pw + w, 3] = z * np.arange(y0, y0 + h, dtype=np.float32)[:, None]
    means = cv2.resize(stack, (nc, nr), interpolation=cv2.INTER_AREA).reshape(-1, 4).astype(np.float64)
    held = means[:, 0] > 0.5 / (s * s)
    cnt = np.rint(means[held, 0] * (s * s))
    sz, suz, svz = (means[held, k] for k in (1, 2, 3))  # each / s^2: the ratios below do not mind
    pts = np.stack([(suz - intrinsics.cx * sz) / intrinsics.fx, (svz - intrinsics.cy * sz) / intrinsics.fy, sz],
                   axis=1) / means[held, :1]
    return pts, cnt


def _with_profile_yaw(e: Ellipsoid, depth_m: np.ndarray, labels: np.ndarray, label: int,
                      intrinsics: CameraIntrinsics, up_cam: np.ndarray, name: str,
                      config: EllipsoidConfig, axis_px: tuple[float, float] | None = None) -> Ellipsoid:
    """The trunk ellipsoid turned about the vertical to the weighted mean of its yaw and its front-profile yaw.

    Only within the profile's small-yaw range (FacingConfig.max_yaw_deg); beyond it, or without
    a profile estimate (too few rows bounded by the trunk's own contour), the moments alone.
    Returns (the ellipsoid, whether the profile took part).
    """
    n, _ = facing_normal(e, up_cam)
    moment_yaw = trunk_yaw_deg(n, e.center_m, up_cam)
    if abs(moment_yaw) > config.facing.max_yaw_deg:
        return e, False
    est = front_profile_yaw(depth_m, labels, label, intrinsics, up_cam, occluders=OCCLUDERS.get(name, ()),
                            depth_ratio=config.depth_ratio.get(name, 1.0), axis_px=axis_px, config=config.facing)
    if not est:
        return e, False
    w = config.facing_profile_weight
    return rotate_about_vertical(e, up_cam, w * (est.yaw_deg - moment_yaw)), True


def pelvis_band_yaw(depth_m: np.ndarray, labels: np.ndarray, intrinsics: CameraIntrinsics, up_cam: np.ndarray,
                    *, band_m: float, depth_ratio: float, config: FacingConfig = FacingConfig()):
    """The front-profile yaw (trunk_facing) of the lower body's top band_m: the hips, below the lower trunk.

    The band's slices must be bounded by its own silhouette (an arm or a lower-trunk pixel
    beyond a slice's end hides it). Returns (a FacingEstimate or FacingFailure, the band's image rows).
    """
    lb = int(PartLabel.LOWER_BODY)
    rows = np.nonzero((labels[::2] == lb).any(axis=1))[0]
    if len(rows) == 0:
        return FacingFailure("no lower body in the image"), 0
    top = 2 * int(rows[0])
    z = depth_m[top:top + 8][labels[top:top + 8] == lb]
    z = z[z > 0]
    if z.size == 0:
        return FacingFailure("no depth on the lower body's top"), 0
    n_band = int(np.ceil(band_m * intrinsics.fy / float(np.median(z))))
    band = labels.copy()
    below = band[top + n_band:]
    below[below == lb] = 0
    occ = OCCLUDERS["lower_trunk"] + (int(PART_LABELS["lower_trunk"]),)
    est = front_profile_yaw(depth_m, band, lb, intrinsics, up_cam, occluders=occ, depth_ratio=depth_ratio,
                            config=config)
    return est, n_band


def _with_pelvis_yaw(e: Ellipsoid, depth_m: np.ndarray, labels: np.ndarray, intrinsics: CameraIntrinsics,
                     up_cam: np.ndarray, name: str, config: EllipsoidConfig) -> Ellipsoid:
    """The lower trunk turned about the vertical to its pelvis band's yaw (EllipsoidConfig.pelvis_yaw_parts), if measured."""
    est, n_band = pelvis_band_yaw(depth_m, labels, intrinsics, up_cam, band_m=config.pelvis_band_m,
                                  depth_ratio=config.depth_ratio.get(name, 1.0), config=config.facing)
    if not est or est.n_rows < config.pelvis_min_row_share * n_band:
        return e
    n, _ = facing_normal(e, up_cam)
    turned = rotate_about_vertical(e, up_cam, est.yaw_deg - trunk_yaw_deg(n, e.center_m, up_cam))
    return NotedEllipsoid(turned.center_m, turned.radii_m, turned.R, turned.estimated,
                          note=f"yaw from the pelvis band below ({est.n_rows} of {n_band} rows): arms hide "
                               f"the ends of most of its own rows")


def _trunk_axis_px(fits: Mapping[str, Ellipsoid | FitFailure], up_cam: np.ndarray, intrinsics: CameraIntrinsics,
                   min_roll_deg: float = 6.0, max_tilt_deg: float = 45.0) -> tuple[float, float] | None:
    """The image direction (du, dv) of the trunk's axis (lower -> upper trunk centre) when it leans sideways.

    The front profile is cut across it (trunk_facing): a trunk leaning sideways is then cut
    across its own axis, not obliquely through its ends. None (the profile is cut along the
    image rows) when a trunk is not fitted, when the axis leans sideways by less than
    min_roll_deg (docs/nisa_definitions.md: upright within ~5 deg; cutting an upright trunk's
    shoulders along a slightly mis-measured axis only adds error), or is tilted past
    max_tilt_deg (not a standing trunk).
    """
    ut, lt = fits.get("upper_trunk"), fits.get("lower_trunk")
    if not isinstance(ut, Ellipsoid) or not isinstance(lt, Ellipsoid):
        return None
    up = up_cam / np.linalg.norm(up_cam)
    d = ut.center_m - lt.center_m
    vertical = float(d @ up)
    n = float(np.linalg.norm(d))
    if n < 1e-3 or vertical / n < np.cos(np.radians(max_tilt_deg)):
        return None
    toward = -lt.center_m - (-lt.center_m @ up) * up
    toward /= np.linalg.norm(toward)
    left = np.cross(up, toward)
    if abs(np.degrees(np.arctan2(d @ left, vertical))) < min_roll_deg:
        return None
    uv = intrinsics.project(np.stack([lt.center_m, ut.center_m]))
    duv = uv[1] - uv[0]
    m = float(np.linalg.norm(duv))
    return (float(duv[0] / m), float(duv[1] / m)) if m > 1.0 else None


def _trunk_midline_px(labels: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """The trunk's midline in the image: (column, row) centroids of the head and the lower trunk."""
    ends = []
    for name in ("head", "lower_trunk"):
        vs, us = np.nonzero(labels[::2, ::2] == int(PART_LABELS[name]))
        if len(vs) < 10:
            return None
        ends.append((2.0 * float(us.mean()), 2.0 * float(vs.mean())))
    return ends[0], ends[1]


# --- reverse tree: estimating occluded parts (paper, Results) ---------------------------------

def long_axis(e: Ellipsoid) -> np.ndarray:
    return e.R[:, 0]


def axis_end(e: Ellipsoid, toward: np.ndarray) -> np.ndarray:
    """The end of the ellipsoid's long axis nearer the point `toward`."""
    a = long_axis(e) * e.radii_m[0]
    p1, p2 = e.center_m + a, e.center_m - a
    return p1 if np.linalg.norm(p1 - toward) <= np.linalg.norm(p2 - toward) else p2


def _frame_from_long(long_dir: np.ndarray, hint: np.ndarray) -> np.ndarray:
    """Right-handed R with column 0 = long_dir and column 1 as close to `hint` as possible."""
    x = long_dir / np.linalg.norm(long_dir)
    y = hint - (hint @ x) * x
    if np.linalg.norm(y) < 1e-6:
        y = np.cross(x, np.array([1.0, 0.0, 0.0]))
        if np.linalg.norm(y) < 1e-6:
            y = np.cross(x, np.array([0.0, 0.0, 1.0]))
    y /= np.linalg.norm(y)
    return np.stack([x, y, np.cross(x, y)], axis=1)


def _radii(name: str, previous: EllipsoidModel | None) -> np.ndarray:
    if previous is not None and name in previous.parts and not previous.parts[name].estimated:
        return previous.parts[name].radii_m.copy()
    return np.array(DEFAULT_RADII_M[name])


def person_axes(up_cam: np.ndarray, trunk_center: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(toward_robot, person_left) horizontal unit vectors for a person facing the camera."""
    toward = -trunk_center - (-trunk_center @ up_cam) * up_cam
    toward /= np.linalg.norm(toward)
    return toward, np.cross(up_cam, toward)


def shoulder_point(upper_trunk: Ellipsoid, side: str, up_cam: np.ndarray) -> np.ndarray:
    """The shoulder joint of `side` ("left"/"right", the person's) from the upper trunk ellipsoid."""
    up_axis = long_axis(upper_trunk)
    if up_axis @ up_cam < 0:
        up_axis = -up_axis
    _, left = person_axes(up_cam, upper_trunk.center_m)
    lateral = left - (left @ up_axis) * up_axis
    lateral /= np.linalg.norm(lateral)
    # The ellipsoid's half-breadth along the lateral direction.
    Q = upper_trunk.R @ np.diag(upper_trunk.radii_m ** 2) @ upper_trunk.R.T
    half_breadth = float(np.sqrt(lateral @ Q @ lateral))
    sign = 1.0 if side == "left" else -1.0
    return upper_trunk.center_m + 0.8 * upper_trunk.radii_m[0] * up_axis + sign * 0.85 * half_breadth * lateral


def build_model(fits: Mapping[str, Ellipsoid | FitFailure], *, up_cam: np.ndarray,
                previous: EllipsoidModel | None = None) -> EllipsoidModel:
    """The seven-part reverse-tree model: fitted parts as they are, missing ones estimated.

    Estimation (paper, Results: "ellipsoid parameters from previous frames and the present
    location of adjoining body parts"): sizes from the previous model (or anthropometric
    defaults), placed against the adjoining part of the reverse tree. Estimated parts carry
    ``estimated=True`` and are never used to measure a NISA feature.
    """
    up = np.asarray(up_cam, dtype=np.float64)
    up /= np.linalg.norm(up)
    parts: dict[str, Ellipsoid] = {n: e for n, e in fits.items() if isinstance(e, Ellipsoid)}
    shift = np.zeros(3)
    if previous is not None and "upper_trunk" in parts and "upper_trunk" in previous.parts:
        shift = parts["upper_trunk"].center_m - previous.parts["upper_trunk"].center_m

    def moved(prev: Ellipsoid) -> Ellipsoid:
        return Ellipsoid(prev.center_m + shift, prev.radii_m, prev.R, True)

    # Trunks and head first (the arms need the shoulders).
    if "upper_trunk" not in parts:
        r = _radii("upper_trunk", previous)
        if "head" in parts:
            head = parts["head"]
            center = head.center_m - up * (head.radii_m[0] + 0.04 + r[0])
        elif previous is not None and "upper_trunk" in previous.parts:
            center = previous.parts["upper_trunk"].center_m
        else:
            center = None
        if center is not None:
            toward, left = person_axes(up, center)
            parts["upper_trunk"] = Ellipsoid(center, r, np.stack([up, left, np.cross(up, left)], 1), True)
    if "head" not in parts and "upper_trunk" in parts:
        if previous is not None and "head" in previous.parts:
            parts["head"] = moved(previous.parts["head"])
        else:
            ut = parts["upper_trunk"]
            r = _radii("head", previous)
            toward, left = person_axes(up, ut.center_m)
            parts["head"] = Ellipsoid(ut.center_m + up * (ut.radii_m[0] + 0.04 + r[0]), r,
                                      np.stack([up, left, np.cross(up, left)], 1), True)
    if "lower_trunk" not in parts and "upper_trunk" in parts:
        ut = parts["upper_trunk"]
        r = _radii("lower_trunk", previous)
        axis = long_axis(ut) if long_axis(ut) @ up > 0 else -long_axis(ut)
        toward, left = person_axes(up, ut.center_m)
        parts["lower_trunk"] = Ellipsoid(ut.center_m - axis * (ut.radii_m[0] + r[0]), r,
                                         _frame_from_long(axis, left), True)
    if "upper_trunk" not in parts:
        return EllipsoidModel(parts=_ordered(parts))  # nothing to hang arms on

    ut = parts["upper_trunk"]
    for side in ("left", "right"):
        lower, upper = f"{side}_lower_arm", f"{side}_upper_arm"
        shoulder = shoulder_point(ut, side, up)
        if upper not in parts:
            r = _radii(upper, previous)
            if lower in parts:
                elbow = axis_end(parts[lower], shoulder)
            else:
                elbow = shoulder - up * 2.0 * r[0]
            seg = elbow - shoulder
            length = float(np.linalg.norm(seg))
            if length < 1e-3:
                seg, length = -up, 2.0 * r[0]
            r = np.array([0.5 * length, r[1], r[2]])
            parts[upper] = Ellipsoid(shoulder + 0.5 * seg, r, _frame_from_long(seg, np.cross(up, seg)), True)
        if lower not in parts:
            ua = parts[upper]
            elbow = axis_end(ua, 2.0 * ua.center_m - shoulder)  # the end away from the shoulder
            if previous is not None and lower in previous.parts:
                prev = previous.parts[lower]
                direction = long_axis(prev)
                prev_elbow = axis_end(prev, elbow - shift)
                if (prev.center_m - prev_elbow) @ direction < 0:
                    direction = -direction
                parts[lower] = Ellipsoid(elbow + direction * prev.radii_m[0], prev.radii_m, prev.R, True)
            else:
                r = _radii(lower, previous)
                direction = elbow - shoulder
                direction /= max(np.linalg.norm(direction), 1e-9)
                parts[lower] = Ellipsoid(elbow + direction * r[0], r,
                                         _frame_from_long(direction, np.cross(up, direction)), True)
    return EllipsoidModel(parts=_ordered(parts))


def _ordered(parts: Mapping[str, Ellipsoid]) -> dict[str, Ellipsoid]:
    return {n: parts[n] for n in MODEL_PARTS if n in parts}
