"""Paper II-F: the trunk ellipsoids' yaw steps after the moment fit (front profile, shoulders' band, pelvis band).

The trunks' yaw about the vertical is the mean of their thin axis and their front-surface
profile (trunk_facing; EllipsoidConfig.facing_profile_weight): the moments alone turn a
trunk by degrees wherever its surface is not an ellipsoid's. Where arms hide the upper trunk's
contour on most of its slices, the profile is the shoulders' band above them, bisected at the
trunk's midline (EllipsoidConfig.shoulder_band_parts). The lower trunk may take the yaw of its
pelvis band, the hips' rows below it (EllipsoidConfig.pelvis_*; lower_trunk_yaw.band_choice).
ellipsoids.fit_parts applies these steps to its fits; a trunk turned by a band carries a note
(NotedEllipsoid) that nisa_features puts in the feature's reason (docs/nisa_definitions.md:
a trunk's yaw is the normal of its frontal plane). Split out of ellipsoids.py unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping

import numpy as np

from kinect_io.body import PART_LABELS, Ellipsoid, PartLabel
from kinect_io.frames import CameraIntrinsics
from woz_console.perception.ellipsoid_config import OCCLUDERS, EllipsoidConfig
from woz_console.perception.lower_trunk_yaw import band_choice
from woz_console.perception.trunk_facing import (FacingConfig, FacingEstimate, FacingFailure, facing_normal,
                                                 front_profile_yaw, rotate_about_vertical, trunk_yaw_deg)

if TYPE_CHECKING:  # only for annotations: ellipsoids imports this module
    from woz_console.perception.ellipsoids import FitFailure


@dataclass(frozen=True, eq=False)
class NotedEllipsoid(Ellipsoid):
    """A fitted ellipsoid with a note on how one of its features was measured (nisa_features puts it in the feature's reason)."""

    note: str = ""


def _with_profile_yaw(e: Ellipsoid, depth_m: np.ndarray, labels: np.ndarray, label: int,
                      intrinsics: CameraIntrinsics, up_cam: np.ndarray, name: str,
                      config: EllipsoidConfig, axis_px: tuple[float, float] | None = None,
                      midline_px: tuple[tuple[float, float], tuple[float, float]] | None = None
                      ) -> tuple[Ellipsoid, FacingEstimate | None]:
    """The trunk ellipsoid turned about the vertical to the weighted mean of its yaw and its front-profile yaw.

    Only within the profile's small-yaw range (FacingConfig.max_yaw_deg); beyond it, or without
    a profile estimate (too few rows bounded by the trunk's own contour), the moments alone.
    For EllipsoidConfig.shoulder_band_parts whose own profile has fewer than
    shoulder_band_below_share of the slices, the shoulders' band's profile takes its place
    (weight shoulder_band_weight; alone when the moments are past the small-yaw range).
    midline_px: the trunk's image midline, for EllipsoidConfig.profile_midline_parts and
    shoulder_band_parts.
    Returns (the ellipsoid, the profile's estimate when it took part, else None).
    """
    n, _ = facing_normal(e, up_cam)
    moment_yaw = trunk_yaw_deg(n, e.center_m, up_cam)
    band_part = name in config.shoulder_band_parts and midline_px is not None
    if abs(moment_yaw) > config.facing.max_yaw_deg and not band_part:
        return e, None
    est = front_profile_yaw(depth_m, labels, label, intrinsics, up_cam, occluders=OCCLUDERS.get(name, ()),
                            depth_ratio=config.depth_ratio.get(name, 1.0), axis_px=axis_px, config=config.facing)
    mixed_only = (band_part and config.shoulder_band_mix_share is not None
                  and est.n_rows < config.shoulder_band_mix_share * est.n_slices
                  and abs(moment_yaw) <= config.facing.max_yaw_deg)
    if band_part and (est.n_rows < config.shoulder_band_below_share * est.n_slices or mixed_only):
        # arms hide the chest's contour on most of its slices: the shoulders' band above them
        band = front_profile_yaw(depth_m, labels, label, intrinsics, up_cam, occluders=OCCLUDERS.get(name, ()),
                                 depth_ratio=config.depth_ratio.get(name, 1.0), axis_px=axis_px,
                                 midline_px=midline_px, top_share=config.shoulder_band_share, config=config.facing)
        if band:
            # moments past the profile's range with the chest hidden are the arms' pixels, not a turn
            w = 1.0 if abs(moment_yaw) > config.facing.max_yaw_deg else config.shoulder_band_weight
            turned = rotate_about_vertical(e, up_cam, w * (band.yaw_deg - moment_yaw))
            return NotedEllipsoid(turned.center_m, turned.radii_m, turned.R, turned.estimated,
                                  note=f"yaw with the shoulders' band ({band.n_rows} of {band.n_slices} slices, "
                                       f"{band.yaw_deg:.1f} deg): arms hide the chest's contour"), band
    if abs(moment_yaw) > config.facing.max_yaw_deg:
        return e, None
    if not est and name in config.profile_midline_parts and midline_px is not None:
        # too few slices bounded by the trunk's own contour: those an arm bounds, bisected at the midline
        est = front_profile_yaw(depth_m, labels, label, intrinsics, up_cam, occluders=OCCLUDERS.get(name, ()),
                                depth_ratio=config.depth_ratio.get(name, 1.0), axis_px=axis_px,
                                midline_px=midline_px, config=config.facing)
    if not est:
        return e, None
    w = config.facing_profile_weight
    return rotate_about_vertical(e, up_cam, w * (est.yaw_deg - moment_yaw)), est


def pelvis_band_yaw(depth_m: np.ndarray, labels: np.ndarray, intrinsics: CameraIntrinsics, up_cam: np.ndarray,
                    *, band_m: float, depth_ratio: float, config: FacingConfig = FacingConfig(),
                    midline_px: tuple[tuple[float, float], tuple[float, float]] | None = None):
    """The front-profile yaw (trunk_facing) of the lower body's top band_m: the hips, below the lower trunk.

    The band's slices must be bounded by its own silhouette (an arm or a lower-trunk pixel
    beyond a slice's end hides it), or, with midline_px (the trunk's image midline), a slice
    with a hidden end is bisected where it crosses the midline (trunk_facing._slices).
    Returns (a FacingEstimate or FacingFailure, the band's image rows).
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
                            midline_px=midline_px, config=config)
    return est, n_band


def _with_pelvis_yaw(e: Ellipsoid, depth_m: np.ndarray, labels: np.ndarray, intrinsics: CameraIntrinsics,
                     up_cam: np.ndarray, name: str, config: EllipsoidConfig,
                     own_profile: FacingEstimate | None = None,
                     axis_px: tuple[float, float] | None = None,
                     visible_agree_deg: float | None = None) -> Ellipsoid:
    """The lower trunk turned about the vertical to its pelvis band's yaw (EllipsoidConfig.pelvis_yaw_parts), if measured.

    Whether the band counts is lower_trunk_yaw.band_choice's: for a hidden lower trunk (arms hide
    an end of most of its rows; visible_agree_deg None) a band with pelvis_min_row_share of its
    rows; a band with pelvis_fit_min_row_share of its rows within the tolerance of the trunk's
    own fit (pelvis_hidden_agree_deg, or visible_agree_deg for a visible trunk:
    EllipsoidConfig.pelvis_visible_agree_deg); for a visible trunk whose band measured fewer
    rows, the band with its hidden rows bisected at the trunk's midline, on the same terms
    (EllipsoidConfig.pelvis_midline_band); or a band the trunk's own front profile (measured on
    its rows bounded by its own contour, whatever its moments read) agrees with within
    pelvis_agree_deg: two measurements of one frontal plane. own_profile: that profile when
    _with_profile_yaw measured it already (it took part in the fit); measured here otherwise.
    """
    ratio = config.depth_ratio.get(name, 1.0)
    est, n_band = pelvis_band_yaw(depth_m, labels, intrinsics, up_cam, band_m=config.pelvis_band_m,
                                  depth_ratio=ratio, config=config.facing)
    if not est and not n_band:
        return e
    n, _ = facing_normal(e, up_cam)
    fit_yaw = trunk_yaw_deg(n, e.center_m, up_cam)
    hidden = visible_agree_deg is None
    agree_deg = config.pelvis_hidden_agree_deg if hidden else visible_agree_deg

    def own() -> FacingEstimate | FacingFailure:
        return own_profile if own_profile is not None else front_profile_yaw(
            depth_m, labels, int(PART_LABELS[name]), intrinsics, up_cam, occluders=OCCLUDERS.get(name, ()),
            depth_ratio=ratio, axis_px=axis_px, config=config.facing)

    def bisected() -> FacingEstimate | FacingFailure:
        midline = _trunk_midline_px(labels)
        if midline is None:
            return FacingFailure("no trunk midline")
        return pelvis_band_yaw(depth_m, labels, intrinsics, up_cam, band_m=config.pelvis_band_m,
                               depth_ratio=ratio, config=config.facing, midline_px=midline)[0]

    choice = band_choice(est, n_band, fit_yaw, hidden=hidden, agree_deg=agree_deg, own_profile=own,
                         midline_band=bisected, config=config)
    if choice is None:
        return e
    est, why = choice
    turned = rotate_about_vertical(e, up_cam, est.yaw_deg - fit_yaw)
    return NotedEllipsoid(turned.center_m, turned.radii_m, turned.R, turned.estimated,
                          note=f"yaw from the pelvis band below ({est.n_rows} of {n_band} rows): {why}")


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
