"""Paper II-C, step 2: detect the start pose, measure stature and derive waist/hip heights (+ the vertical).

The tracker that confirms the start pose over time and follows the person is init_tracker.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinect_io.frames import RGBDFrame
from woz_console.perception import anthropometry as anth
from woz_console.perception.floor_plane import FloorPlane, fit_floor_plane
from woz_console.perception.mask_views import row_runs
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig
from woz_console.perception.skin import (MODEL_LEN, detect_skin, face_skin_model, skin_map,
                                         with_clothes_model, within_skin_model)
from woz_console.perception.skin_regions import classify_skin_regions
from woz_console.perception.types import Box, Foreground, Initialisation, SkinRegion


@dataclass(frozen=True)
class InitFailure:
    """Why this frame does not show a usable start pose (falsy)."""

    reason: str

    def __bool__(self) -> bool:
        return False


# Both ways the hands can fail to give the stature (no hanging arm found, or one cut off by the
# image's lower edge) when neither floor nor feet are in view.
_NO_STATURE = InitFailure("hands and feet out of view and no floor visible: cannot measure stature, "
                          "step back from the robot")


def person_points(frame: RGBDFrame, mask: np.ndarray, step: int = 2) -> np.ndarray:
    """(N, 3) camera-frame points (metres) of the mask's pixels with depth, every step-th row/column."""
    sub = mask[::step, ::step] & (frame.depth_m[::step, ::step] > 0)
    vs, us = np.nonzero(sub)
    vs, us = vs * step, us * step
    return frame.intrinsics.backproject(us, vs, frame.depth_m[vs, us])


def estimate_vertical(frame: RGBDFrame, foreground: Foreground, *,
                      config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG,
                      points_cam_m: np.ndarray | None = None) -> tuple[np.ndarray, str, FloorPlane | None]:
    """docs/nisa_definitions.md: up_cam from the floor plane, else the init-pose body axis, else camera -y.

    Returns (up_cam (3,), source, floor plane or None). A floor seen only as a thin far strip
    (FloorPlane.depth_spread_m small) gives the floor's height but not the vertical.
    points_cam_m: the person's points (person_points) if already computed.
    """
    floor = None
    fit = fit_floor_plane(frame.depth_m, frame.intrinsics, config=config.floor, exclude=foreground.mask)
    if isinstance(fit, FloorPlane):
        floor = fit
    elif foreground.floor_plane is not None:
        n = foreground.floor_plane
        floor = FloorPlane((n[0], n[1], n[2]), n[3], 0, 0.0)
    axis = _init_pose_axis(frame, foreground.mask, points_cam_m, config)
    if floor is not None and floor.depth_spread_m >= config.floor.min_spread_for_vertical_m:
        n = np.asarray(floor.up_cam, float)
        # The person stands upright in the start pose: a floor normal far from the body axis
        # is a mis-fit (few floor points, or another horizontal surface).
        if axis is None or math.degrees(math.acos(min(1.0, float(n @ axis)))) <= config.initialisation.floor_axis_max_deg:
            return n, "floor", floor
    if axis is not None:
        return axis, "init_pose", floor
    return np.array([0.0, -1.0, 0.0]), "camera_y", floor


def _init_pose_axis(frame: RGBDFrame, mask: np.ndarray, points_cam_m: np.ndarray | None,
                    config: SegmentationConfig) -> np.ndarray | None:
    """The start pose's body axis: through the sections' centres (InitialisationConfig.body_axis_section_centres)
    or the principal axis of the visible points."""
    if config.initialisation.body_axis_section_centres:
        return section_centre_axis(frame, mask, config)
    return _body_axis(points_cam_m if points_cam_m is not None else person_points(frame, mask), config)


def _body_axis(pts: np.ndarray, config: SegmentationConfig) -> np.ndarray | None:
    """The standing person's principal axis (pointing up), if within body_axis_max_tilt_deg of camera -y.

    The axis of the visible front surface, not of the body: see section_centre_axis.
    """
    if pts.shape[0] <= 50:
        return None
    c = pts - pts.mean(axis=0)
    _, _, vt = np.linalg.svd(c[:: max(1, len(c) // 4000)], full_matrices=False)
    a = vt[0] if vt[0][1] < 0 else -vt[0]
    if math.degrees(math.acos(min(1.0, -a[1]))) <= config.initialisation.body_axis_max_tilt_deg:
        return a / np.linalg.norm(a)
    return None


def section_centre_axis(frame: RGBDFrame, mask: np.ndarray,
                        config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG) -> np.ndarray | None:
    """The standing person's axis (pointing up) through the centres of their cross-sections, or None.

    Each image row cuts the body into sections (head, trunk with the hanging arms, two legs).
    A section's centre is on the body's axis; the visible front surface is not (the chest and
    the face lie several cm nearer the camera than the shins, relative to their own centres,
    so the front surface's principal axis leans its top toward the camera: 0.4-1.2 deg of pitch
    on tuning seeds 1-12, 23). What is symmetric about the axis is the silhouette: where the
    line of sight grazes a section (its widest extent, the silhouette's edge) the surface is
    at the section's centre depth. So per row and run of person pixels: the centre column, at
    the mean depth of the run's outer body_axis_edge_share of pixels each side; a row's centre
    = its runs' centres weighted by their pixels; the axis = a line fitted through the rows'
    centres (weighted by pixels; rows off the line by > body_axis_trim_mads MADs dropped, twice).
    None if too few rows or the axis is more than body_axis_max_tilt_deg from camera -y.
    """
    cfg = config.initialisation
    K = frame.intrinsics
    step = max(1, cfg.body_axis_row_step)
    z = frame.depth_m[::step]
    m = mask[::step] & (z > 0)
    h, w = m.shape
    rows, starts, ends = row_runs(m)
    n = ends - starts
    ok = n >= cfg.body_axis_min_run_px
    rows, starts, ends, n = rows[ok], starts[ok], ends[ok], n[ok]
    if len(np.unique(rows)) < cfg.body_axis_min_rows:
        return None
    k = np.maximum(1, np.round(cfg.body_axis_edge_share * n).astype(int))
    cs = np.zeros((h, w + 1))
    cs[:, 1:] = np.cumsum(np.where(m, z, 0.0), axis=1)
    edge_z = (cs[rows, starts + k] - cs[rows, starts] + cs[rows, ends] - cs[rows, ends - k]) / (2 * k)
    P = K.backproject(0.5 * (starts + ends - 1), (rows * step).astype(float), edge_z)
    uniq, inv = np.unique(rows, return_inverse=True)
    wt = np.bincount(inv, weights=n)
    C = np.stack([np.bincount(inv, weights=P[:, j] * n) / wt for j in range(3)], axis=1)
    keep = np.ones(len(C), bool)
    for _ in range(3):
        sw = np.sqrt(wt[keep])
        A = np.stack([C[keep, 1], np.ones(int(keep.sum()))], axis=1) * sw[:, None]
        (ax, bx), *_ = np.linalg.lstsq(A, C[keep, 0] * sw, rcond=None)
        (az, bz), *_ = np.linalg.lstsq(A, C[keep, 2] * sw, rcond=None)
        r = np.hypot(C[:, 0] - (ax * C[:, 1] + bx), C[:, 2] - (az * C[:, 1] + bz))
        new = r <= cfg.body_axis_trim_mads * 1.4826 * float(np.median(r[keep])) + cfg.body_axis_trim_floor_m
        if new.sum() < cfg.body_axis_min_rows:
            break
        keep = new
    a = -np.array([ax, 1.0, az])  # x and z per metre of camera y; up = -y
    a /= np.linalg.norm(a)
    if math.degrees(math.acos(min(1.0, -a[1]))) <= cfg.body_axis_max_tilt_deg:
        return a
    return None


def _lowest_surface_height(frame: RGBDFrame, person: np.ndarray, up: np.ndarray,
                           config: SegmentationConfig) -> float:
    """Median height of the background points within 5 cm of their 3rd height percentile (NaN when
    those points do not form a horizontal surface)."""
    h, w = frame.depth_m.shape
    v0 = int(h * (1.0 - config.floor.rows_fraction))
    step = max(1, config.floor.grid_step_px // 2)
    sub = frame.depth_m[v0::step, ::step]
    vv, uu = np.mgrid[v0:h:step, 0:w:step]
    ok = (sub > 0) & ~person[v0::step, ::step]
    if ok.sum() < 20:
        return float("nan")
    pts = frame.intrinsics.backproject(uu[ok], vv[ok], sub[ok])
    hts = pts @ up
    p3 = float(np.percentile(hts, 3))
    band = hts < p3 + 0.05
    # A floor is horizontal: its lowest points run away from the camera over several rows.
    # The bottoms of vertical faces (furniture, a wall) cut by the image's lower edge sit at
    # one depth each: no floor.
    horiz = pts[band] - np.outer(pts[band] @ up, up)
    dist = np.linalg.norm(horiz, axis=1)
    if float(np.percentile(dist, 95) - np.percentile(dist, 5)) < config.initialisation.floor_strip_min_spread_m:
        return float("nan")
    return float(np.median(hts[band]))


def _region_axis_tilt_deg(r: SkinRegion) -> float:
    b = r.box
    ys, xs = np.nonzero(r.mask[b.y0:b.y1, b.x0:b.x1])
    dx, dy = xs - xs.mean(), ys - ys.mean()
    theta = 0.5 * math.atan2(2 * (dx * dy).mean(), (dx * dx).mean() - (dy * dy).mean())
    return abs(90.0 - abs(math.degrees(theta)))  # 0 = vertical major axis


def _chest_half_breadth(frame: RGBDFrame, foreground: Foreground, heights: np.ndarray, floor_h: float,
                        stature: float, head: SkinRegion, config: SegmentationConfig) -> float | None:
    """The upper trunk's half-breadth in the start pose: silhouette at chest height minus an upper arm.

    The arms hang at the sides, touching the chest: the person's half-width at chest height
    (about the head's centre line, each side) is the chest's half-breadth plus one upper-arm
    diameter. None when the band has too little data or the result is implausible.
    """
    cfg = config.initialisation
    mask = foreground.mask & (frame.depth_m > 0)
    vs, us = np.nonzero(mask)
    if len(vs) != len(heights):
        return None
    band = np.abs(heights - (floor_h + cfg.chest_band_ratio * stature)) <= cfg.chest_band_half_m
    if band.sum() < 20:
        return None
    z = frame.depth_m[vs[band], us[band]]
    lateral_m = (us[band] - frame.intrinsics.cx) * z / frame.intrinsics.fx
    hb = head.box
    hy, hx = np.nonzero(head.mask[hb.y0:hb.y1, hb.x0:hb.x1])
    mid = (float(np.median(hx)) + hb.x0 - frame.intrinsics.cx) * head.depth_m / frame.intrinsics.fx
    left, right = lateral_m[lateral_m > mid] - mid, mid - lateral_m[lateral_m < mid]
    if left.size < 10 or right.size < 10:
        return None
    half = 0.5 * (float(np.percentile(left, 99)) + float(np.percentile(right, 99)))
    chest = half - cfg.upper_arm_diameter_ratio * stature
    lo, hi = cfg.chest_half_breadth_ratio_range
    return chest if lo * stature <= chest <= hi * stature else None


def detect_initialisation(frame: RGBDFrame, foreground: Foreground, *,
                          config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG) -> Initialisation | InitFailure:
    """One frame: is this the start pose (standing facing the robot, arms hanging)? Measure the person if so.

    Stature = measured top of head to the floor along up_cam (the fitted floor plane, else the
    lowest foot point, which must then be in view). Shoulder, waist and hip heights follow
    from stature (anthropometry.py).
    """
    cfg = config.initialisation
    if not foreground.found:
        return InitFailure(foreground.reason or "no single person in view")
    pts = person_points(frame, foreground.mask, step=1)
    if pts.shape[0] < 100:
        return InitFailure("too few depth readings on the person")
    up, source, floor = estimate_vertical(frame, foreground, config=config, points_cam_m=pts)
    heights = pts @ up
    # Top of the head: the k-th highest point (robust to a few stray readings; a percentile
    # would sit several cm below the crown's apex on a round head).
    k = min(len(heights) - 1, cfg.head_top_rank)
    head_top = float(np.partition(heights, len(heights) - 1 - k)[len(heights) - 1 - k])
    H_img = frame.depth_m.shape[0]
    ys = np.nonzero(foreground.mask.any(axis=1))[0]
    if ys[0] <= 1:
        return InitFailure("the top of the head is out of view: step back from the robot")
    floor_h, stature_source = _floor_height(frame, foreground, pts, heights, up, source, floor, config)
    if stature_source in ("floor", "floor_strip") and head_top - floor_h < anth.STATURE_MIN_M:
        # That "floor" is a desk, a box or a shelf (horizontal too, and below the person's
        # lowest visible point when the legs are cut off by the view): too high for a floor,
        # nor is its normal the vertical.
        stature_source = "fingertips"
        if source == "floor":
            axis = _init_pose_axis(frame, foreground.mask, pts, config)
            up, source = (axis, "init_pose") if axis is not None else (up, source)
            heights = pts @ up
            head_top = float(np.partition(heights, len(heights) - 1 - k)[len(heights) - 1 - k])
    if stature_source == "fingertips":
        # No floor in view and the feet cut off: provisional heights from the mean adult
        # stature until the hanging hands give the estimate (below).
        floor_h = head_top - anth.STATURE_NOMINAL_M
    stature = head_top - floor_h
    if not np.isfinite(stature) or not (anth.STATURE_MIN_M <= stature <= anth.STATURE_MAX_M):
        return InitFailure(f"measured stature {stature:.2f} m is implausible (not standing upright?)")
    # Start pose: a face (Table I Case 1) at the top, a hanging lower arm (Case 2) either side.
    def height_of(r: SkinRegion) -> float:
        b = r.box
        ys_, xs_ = np.nonzero(r.mask[b.y0:b.y1, b.x0:b.x1])
        p = frame.intrinsics.backproject(xs_.mean() + b.x0, ys_.mean() + b.y0, r.depth_m)
        return float(p @ up)

    # The face: Case 1, or -- arms hanging free, so nothing touches it -- a Case 3b region at
    # the top no bigger than N_CAmax (a long bare neck, a shirt collar of skin colour).
    ta = config.table_i

    def faces(regions) -> list[SkinRegion]:
        return [r for r in regions.regions if r.case == "head"
                or (r.case == "two_touching" and head_top - height_of(r) <= cfg.head_max_below_top_m
                    and r.n_pixels * r.depth_m ** 2 / (frame.intrinsics.fx * frame.intrinsics.fy) <= ta.crossed_area_max_m2)]

    def skin_regions(model: tuple[float, ...]):
        skin = detect_skin(frame, foreground, config=config, model=model)
        return classify_skin_regions(skin, frame.depth_m, frame.intrinsics, config=config,
                                     fallback_depth_m=foreground.person_depth_m)

    regions = skin_regions(())
    heads = faces(regions)
    model: tuple[float, ...] = ()
    if heads:
        # The person's own skin chromaticity from the face (SkinConfig.face_model_*): a shirt
        # whose shading dips into the Chai & Ngan box no longer joins the arms or the face.
        top = max(heads, key=lambda r: height_of(r))
        if head_top - height_of(top) <= cfg.head_max_below_top_m:
            model = face_skin_model(frame.rgb, top.mask, config=config.skin)
    if not model:
        # No clean face at the top: a cream or pink shirt whose shading falls in the Chai &
        # Ngan box can join the neck and face into one big region. The face is where the
        # anthropometry puts it: the skin between the head's top and the chin (0.130 H below
        # it, Drillis & Contini). Its chromaticity is the person's skin model.
        model = face_skin_model(frame.rgb, _face_band(frame, regions.mask, up, head_top,
                                                      anth.HEAD_TOP_TO_CHIN_RATIO * stature),
                                config=config.skin)
    if model:
        # A shirt of (nearly) the skin's own colour passes that model too and would join face,
        # neck and arms in this and every later frame: the person's clothes get a model of their
        # own, and skin must then lie nearer the face's chromaticity than the shirt's.
        model = _with_clothes(frame, foreground, up, head_top, stature, model, config)
        regions = skin_regions(model)
        heads = faces(regions)
    arms = [r for r in regions.regions if r.case == "lower_arm"]
    shoulder_row = _shoulder_row(frame, foreground, cfg) if not heads and cfg.skin_coloured_clothes else None
    if shoulder_row is not None:
        # A shirt of the skin's own colour (beige, salmon; or no shirt): face, neck and shirt
        # are one region. The face is the skin at the top of the silhouette, above the
        # shoulders (where the silhouette widens past any head): cut there and classify.
        above = regions.mask.copy()
        above[shoulder_row:] = False
        heads = faces(classify_skin_regions(above, frame.depth_m, frame.intrinsics, config=config,
                                            fallback_depth_m=foreground.person_depth_m))
    if not heads:
        return InitFailure("no face visible: stand facing the robot")

    head = max(heads, key=lambda r: height_of(r))
    if head_top - height_of(head) > cfg.head_max_below_top_m:
        return InitFailure("the face is not at the top of the person")
    head_x = head.box.centroid_px[0]
    shoulder_h = floor_h + anth.SHOULDER_HEIGHT_RATIO * stature
    elbow_h = floor_h + anth.ELBOW_HEIGHT_RATIO * stature
    # A hanging lower arm ends at the fingertips (0.377 H), above the knee (0.285 H, Drillis &
    # Contini); bare legs or skin-coloured trousers are long vertical skin regions too, but
    # run lower. Without a floor the knee's height is unknown: a leg then runs on to the
    # bottom of the view, a hand that ends there cannot be told from one (nor measured).

    def at_bottom(r: SkinRegion) -> bool:
        return r.box.y1 >= H_img - 1 - cfg.bottom_margin_px

    knee_h = floor_h + anth.KNEE_HEIGHT_RATIO * stature

    def ends_like_a_hand(r: SkinRegion) -> bool:
        if stature_source == "fingertips":
            return not at_bottom(r)
        return _height_percentile(frame, r, up, 2) > knee_h

    hanging = [r for r in arms if _region_axis_tilt_deg(r) <= cfg.arm_max_tilt_deg
               and height_of(r) < shoulder_h and ends_like_a_hand(r)]
    left = [r for r in hanging if r.box.centroid_px[0] > head_x]
    right = [r for r in hanging if r.box.centroid_px[0] < head_x]
    chest = _chest_half_breadth(frame, foreground, heights, floor_h, stature, head, config)
    if (not left or not right) and cfg.skin_coloured_clothes:
        # The hanging arms touch a skin-coloured shirt and join it. The lower arms are the skin
        # below the elbow (0.630 H, Drillis & Contini) lateral to the trunk: beyond the hips'
        # half-breadth (the measured chest's x HIP/CHEST breadth ratio, else 0.191 H / 2).
        trunk_half = (chest if chest is not None else 0.5 * anth.CHEST_BREADTH_RATIO * stature) \
            * anth.HIP_BREADTH_RATIO / anth.CHEST_BREADTH_RATIO
        mid_m = (head_x - frame.intrinsics.cx) * head.depth_m / frame.intrinsics.fx
        side = _lateral_skin_mask(frame, regions.mask, up, elbow_h, mid_m, trunk_half)
        low = classify_skin_regions(side, frame.depth_m, frame.intrinsics, config=config,
                                    fallback_depth_m=foreground.person_depth_m)
        # Such a forearm starts at the elbow cut (or a long sleeve's end just below it), runs
        # at least half the elbow-to-fingertip length (0.254 H) and reaches below the hip:
        # hands clasped in front or behind the back leave only short stubs at the elbows out
        # here, and the outer edge of a thigh starts lower.
        reach_m = 0.5 * (anth.FOREARM_LENGTH_RATIO + anth.HAND_LENGTH_RATIO) * stature
        hip_h = floor_h + anth.HIP_HEIGHT_RATIO * stature
        start_h = elbow_h - cfg.sleeve_below_elbow_ratio * stature
        low_arms = [r for r in low.regions if r.case == "lower_arm" and _region_axis_tilt_deg(r) <= cfg.arm_max_tilt_deg
                    and (r.box.y1 - r.box.y0) * r.depth_m / frame.intrinsics.fy >= reach_m
                    and ends_like_a_hand(r) and _height_percentile(frame, r, up, 2) < hip_h
                    and _height_percentile(frame, r, up, 98) > start_h]
        left = left or [r for r in low_arms if r.box.centroid_px[0] > head_x]
        right = right or [r for r in low_arms if r.box.centroid_px[0] < head_x]
    if not left or not right:
        if stature_source == "fingertips" and any(at_bottom(r) for r in arms):
            return _NO_STATURE
        return InitFailure("arms not hanging at the sides (need a bare lower arm either side)")
    if stature_source in ("fingertips", "floor_strip"):
        # Stature from the hanging arms: head top to fingertips is 1 - (0.485 - 0.108) = 0.623 H
        # (Drillis & Contini wrist height minus hand length). The lowest 2 % of each side's
        # lower-arm pixels are its fingertips; the lower side counts (a hand cut short at a
        # depth edge only shortens the estimate). A far floor strip may instead be the top of
        # a box or a low shelf (it, too, is horizontal and the lowest surface in view when
        # the floor itself is not): both errors make the person shorter, so the taller of the
        # two estimates stands.
        hands = [max(side, key=lambda r: r.n_pixels) for side in (left, right)]
        if any(at_bottom(r) for r in hands) and stature_source == "fingertips":
            return _NO_STATURE
        tips = [_fingertip_height(frame, foreground, r, up, model, config) for r in hands]
        from_tips = (head_top - min(tips)) / (1.0 - anth.FINGERTIP_HEIGHT_RATIO)
        if any(at_bottom(r) for r in hands) or (stature_source == "floor_strip"
                                                 and not from_tips > stature + cfg.floor_below_person_tol_m):
            from_tips = stature
        elif stature_source == "floor_strip":
            stature_source = "fingertips"
        stature = from_tips
        if not np.isfinite(stature) or not (anth.STATURE_MIN_M <= stature <= anth.STATURE_MAX_M):
            return InitFailure(f"stature {stature:.2f} m (estimated from the hands: floor and feet out of view) "
                               "is implausible: step back from the robot")
        floor_h = head_top - stature
        shoulder_h = floor_h + anth.SHOULDER_HEIGHT_RATIO * stature
        chest = _chest_half_breadth(frame, foreground, heights, floor_h, stature, head, config)
    return Initialisation(
        chest_half_breadth_m=chest,
        stature_m=stature,
        head_top_height_m=head_top,
        shoulder_height_m=shoulder_h,
        waist_height_m=floor_h + anth.WAIST_HEIGHT_RATIO * stature,
        hip_height_m=floor_h + anth.HIP_HEIGHT_RATIO * stature,
        up_cam=tuple(float(v) for v in up),
        t_s=float(frame.t_s),
        person_depth_m=float(foreground.person_depth_m),
        vertical_source=source,
        skin_rg=model,
        stature_source=stature_source,
    )


def _floor_height(frame: RGBDFrame, foreground: Foreground, pts: np.ndarray, heights: np.ndarray,
                  up: np.ndarray, source: str, floor: FloorPlane | None,
                  config: SegmentationConfig) -> tuple[float, str]:
    """The floor's height along up under the person and how it was found (Initialisation.stature_source).

    "floor": the fitted floor plane, trusted for the vertical, where the vertical through the
    person's centroid meets it. "floor_strip": a far strip of floor (its tilt unreliable): the
    lowest horizontal surface in view. "feet": the feet in view, no floor: their lowest point.
    "fingertips": none of these (NaN: the caller estimates stature from the hanging hands).
    """
    cfg = config.initialisation
    # The floor lies below everything of the person that is in view (a desk or a box top is
    # horizontal too, but the person's legs go on below it).
    lowest_person = float(np.percentile(heights, cfg.lowest_point_percentile))
    if floor is not None and source == "floor":
        n_f = np.asarray(floor.up_cam)
        c = pts.mean(axis=0)
        t = (n_f @ c + floor.camera_height_m) / max(1e-6, float(n_f @ up))
        if float(up @ c - t) <= lowest_person + cfg.floor_below_person_tol_m:
            return float(up @ c - t), "floor"
    strip = _lowest_surface_height(frame, foreground.mask, up, config)
    if np.isfinite(strip) and strip <= lowest_person + cfg.floor_below_person_tol_m:
        return strip, "floor_strip"
    ys = np.nonzero(foreground.mask.any(axis=1))[0]
    if ys[-1] < frame.depth_m.shape[0] - 1 - cfg.bottom_margin_px:
        return lowest_person, "feet"
    return float("nan"), "fingertips"


def _height_percentile(frame: RGBDFrame, region: SkinRegion, up: np.ndarray, q: float) -> float:
    """Height along up of a region's pixels at percentile q (at the region's depth): 2 = its
    lowest 2 %, 98 = its highest 2 %."""
    b = region.box
    ys, xs = np.nonzero(region.mask[b.y0:b.y1, b.x0:b.x1])
    h = frame.intrinsics.backproject((xs + b.x0).astype(float), (ys + b.y0).astype(float),
                                     np.full(len(ys), max(region.depth_m, 0.3))) @ np.asarray(up, float)
    return float(np.percentile(h, q))


def _fingertip_height(frame: RGBDFrame, foreground: Foreground, region: SkinRegion, up: np.ndarray,
                      model: tuple[float, ...], config: SegmentationConfig) -> float:
    """Height along up of a hanging lower arm's fingertips, at the region's depth.

    The region may end above them: the hand can be a region of its own below a narrow wrist,
    and the depth foreground often loses the thin fingers at the depth edge. So the person's
    own skin colour (no foreground limit) is followed down the region's own columns (+-2 px)
    for up to one hand length (0.108 H at the nominal stature), across gaps of a few rows (a
    wrist), until a row has no skin there or skin fills the band to both edges (a skin-coloured
    thigh or trousers beside the hand, not a hand).
    """
    cfg = config.initialisation
    b = region.box
    z = max(region.depth_m, 0.3)
    ys, xs = np.nonzero(region.mask[b.y0:b.y1, b.x0:b.x1])
    low = ys >= ys.max() - 3
    x0, x1 = int(xs[low].min()) + b.x0 - 2, int(xs[low].max()) + b.x0 + 3
    H, W = frame.depth_m.shape
    x0, x1 = max(0, x0), min(W, x1)
    reach_px = int(round(anth.HAND_LENGTH_RATIO * anth.STATURE_NOMINAL_M * frame.intrinsics.fy / z))
    y_end = min(H, b.y0 + int(ys.max()) + 1 + reach_px)
    box = Box(x0, b.y0 + int(ys.max()), x1, y_end)
    bottom = b.y0 + int(ys.max())
    if box.y1 > box.y0 + 1 and x1 > x0 + 2:
        everywhere = Foreground(np.ones((H, W), bool), True)
        band = detect_skin(frame, everywhere, config=config, box=box, model=model)[box.y0:box.y1, x0:x1]
        gap = 0
        for i, row in enumerate(band[1:], start=1):
            if row[0] and row[-1]:
                break
            if row.any():
                bottom, gap = box.y0 + i, 0
            else:
                gap += 1
                if gap > cfg.wrist_gap_px:
                    break
    v = float(bottom)
    u = 0.5 * (x0 + x1)
    return float(frame.intrinsics.backproject(np.array([u]), np.array([v]), np.array([z]))[0] @ np.asarray(up, float))


def _with_clothes(frame: RGBDFrame, foreground: Foreground, up: np.ndarray, head_top_m: float,
                  stature_m: float, model: tuple[float, ...], config: SegmentationConfig) -> tuple[float, ...]:
    """The face model, with a model of each garment added (skin.with_clothes_model) whose pixels
    stray into the skin test and whose colour can be told apart (InitialisationConfig.clothes_*):
    the shirt on the trunk, the trousers on the thighs."""
    cfg = config.initialisation
    if len(model) != MODEL_LEN:
        return model
    vs, us = np.nonzero(foreground.mask & (frame.depth_m > 0))
    if vs.size < 100:
        return model
    p = frame.intrinsics.backproject(us, vs, frame.depth_m[vs, us])
    h = p @ np.asarray(up, float)
    floor_h = head_top_m - stature_m
    # The body's centre line: the person's points within a head-top-to-chin band (the face).
    face = h >= head_top_m - anth.HEAD_TOP_TO_CHIN_RATIO * stature_m
    if not face.any():
        return model
    central = np.abs(p[:, 0] - float(np.median(p[face, 0]))) <= cfg.clothes_half_breadth_ratio * stature_m
    garments = []
    for lo, hi in (cfg.clothes_band_ratios, cfg.trousers_band_ratios):
        sel = central & (h >= floor_h + lo * stature_m) & (h <= floor_h + hi * stature_m)
        if sel.sum() < config.skin.face_model_min_px:
            continue
        rgb = frame.rgb[vs[sel], us[sel]][None]
        passes = skin_map(rgb, config=config.skin)[0] & within_skin_model(rgb, model, config=config.skin)[0]
        if passes.mean() < cfg.clothes_min_skin_fraction:
            continue
        worn = np.zeros(foreground.mask.shape, bool)
        worn[vs[sel], us[sel]] = True  # the whole garment's colour, not only its strays
        clothes = face_skin_model(frame.rgb, worn, config=config.skin)
        if clothes and math.hypot(clothes[0] - model[0], clothes[1] - model[1]) >= cfg.clothes_min_separation_rg:
            garments.append(clothes)
    return with_clothes_model(model, *garments)


def _shoulder_row(frame: RGBDFrame, foreground: Foreground, cfg) -> int | None:
    """The first image row below the top of the person's silhouette whose extent (first to last
    person pixel) exceeds shoulder_min_width_m at the person's depth: the shoulder line in the
    start pose. None if there is no such row."""
    mask = foreground.mask
    rows = np.nonzero(mask.any(axis=1))[0]
    if not rows.size or foreground.person_depth_m <= 0:
        return None
    sub = mask[rows[0]:rows[-1] + 1]
    has = sub.any(axis=1)
    first = np.argmax(sub, axis=1)
    last = sub.shape[1] - 1 - np.argmax(sub[:, ::-1], axis=1)
    width_m = np.where(has, last - first + 1, 0) * foreground.person_depth_m / frame.intrinsics.fx
    wide = np.nonzero(width_m > cfg.shoulder_min_width_m)[0]
    return int(rows[0] + wide[0]) if wide.size else None


def _lateral_skin_mask(frame: RGBDFrame, skin_mask: np.ndarray, up: np.ndarray, height_m: float,
                       mid_m: float, half_m: float) -> np.ndarray:
    """(H, W) bool: the skin pixels (with depth) lower than height_m along up and more than half_m
    to either side of the camera-frame x = mid_m (the head's centre line)."""
    out = np.zeros(skin_mask.shape, bool)
    vs, us = np.nonzero(skin_mask)
    z = frame.depth_m[vs, us]
    ok = z > 0
    vs, us, z = vs[ok], us[ok], z[ok]
    if vs.size:
        p = frame.intrinsics.backproject(us, vs, z)
        sel = (p @ np.asarray(up, float) < height_m) & (np.abs(p[:, 0] - mid_m) > half_m)
        out[vs[sel], us[sel]] = True
    return out


def _face_band(frame: RGBDFrame, skin_mask: np.ndarray, up: np.ndarray, head_top_m: float,
               band_m: float) -> np.ndarray:
    """(H, W) bool: the skin pixels whose height lies within band_m below the head's top."""
    out = np.zeros(skin_mask.shape, bool)
    vs, us = np.nonzero(skin_mask)
    z = frame.depth_m[vs, us]
    ok = z > 0
    vs, us, z = vs[ok], us[ok], z[ok]
    if not vs.size:
        return out
    p = frame.intrinsics.backproject(us, vs, z)
    h = p @ np.asarray(up, float)
    sel = h >= head_top_m - band_m
    out[vs[sel], us[sel]] = True
    return out
