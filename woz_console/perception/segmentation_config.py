"""Every threshold of segmentation steps 1-6 (paper II-C, II-D, Table I), with its derivation; loadable from TOML."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, is_dataclass, replace
from pathlib import Path

from kinect_io.errors import InputError
from woz_console.perception.classification_config import read_toml_config
from woz_console.perception import anthropometry as anth


def _ellipse_area_m2(breadth_m: float, length_m: float) -> float:
    return math.pi / 4.0 * breadth_m * length_m


def _ellipse_perimeter_m(breadth_m: float, length_m: float) -> float:
    # Ramanujan's first approximation, semi-axes a, b.
    a, b = breadth_m / 2.0, length_m / 2.0
    return math.pi * (3 * (a + b) - math.sqrt((3 * a + b) * (a + 3 * b)))


# Digitised perimeters: P_i counts boundary pixels (region pixels with a 4-neighbour outside).
# For a smooth convex outline that count is 0.90-1.0 x its length in pixels (0.90 for a
# circle: the 8-connected boundary steps diagonally); real skin maps have ragged edges that
# add ~5-10 % (measured on the PCL five-people frame's forearms: P = 1.06 x 2 (l + b)); faces
# with hair strands and ears up to ~30 %.
_P_SMOOTH = 0.90
_P_RAGGED = 1.10
_P_RAGGED_HEAD = 1.30

_H, _A = anth.HEAD_SKIN_BREADTH_M, anth.HEAD_SKIN_LENGTH_M
_LAL, _LAB = anth.LOWER_ARM_SKIN_LENGTH_M, anth.LOWER_ARM_SKIN_BREADTH_M
# A lower arm is a tapering strip: area ~ 0.85 x length x breadth.
_ARM_FILL = 0.85


@dataclass(frozen=True)
class ForegroundConfig:
    """Paper II-C, depth-based person extraction."""

    # Kinect v1 range used by the paper (II-D-1: "within the depth range ... 0.5-4 m").
    min_depth_m: float = 0.5
    max_depth_m: float = 4.0
    # Neighbouring pixels belong to one surface unless their depths differ by more than
    # edge_sigmas x (axial noise + one disparity step), never less than edge_min_m. Axial
    # noise sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m (Nguyen, Izadi & Lovell 2012, Kinect v1);
    # disparity step z^2 / (8 f b) with f = 580 px, b = 0.075 m (1/8-pixel disparity units;
    # Khoshelham & Elberink 2012). At 3 m: 3 x (0.014 + 0.026) = 0.12 m.
    edge_sigmas: float = 3.0
    edge_min_m: float = 0.04
    # When no component is a person at that threshold, once more at edge_retry_sigmas (0: not):
    # at 2.75-3.5 m, 3 x (sigma + step) is 0.10-0.16 m, and a single pair of readings that close
    # (a chair 0.1 m behind the person's side; the body's flank curving back towards a wall 0.3 m
    # behind) joins the person to the background, which is then no person-sized component
    # (tuning seed 11: 2.9 m on 1 frame in 3 of a hold, 3.5 m all 180 frames). At 2 x, two
    # readings on one surface still differ by less: two disparity steps (the quantisation
    # neighbours mostly share) plus twice the axial sd; what it splits apart the union with the
    # attached pieces joins again.
    edge_retry_sigmas: float = 2.0
    ir_focal_px: float = 580.0
    baseline_m: float = 0.075
    # Components adjacent to the person (within merge_gap_px after a depth edge) and at most
    # merge_front_m in front / merge_behind_m behind its median depth are the same person: an
    # arm held out towards the robot reaches ~0.6 m (upper arm + forearm, 0.33 H at H = 1.95).
    merge_gap_px: int = 3
    merge_front_m: float = 0.7
    merge_behind_m: float = 0.35
    # ... and so may a piece smaller than the speck floor (0.01 m^2 at max_depth_m, which
    # candidates for the person must pass): a hand split off at the wrist. A hanging hand is seen
    # edge-on, ~0.03 m thick (hand thickness at the metacarpals, ANSUR II ~0.03 m) and 0.19 m long
    # (0.108 H at H = 1.75 m, Drillis & Contini 1966): 0.0057 m^2, of which the coarse grid's edge
    # test leaves about half (the cell on its depth-edge side: 9-13 mm at 2.3-3.5 m), and a Kinect
    # v1 loses the readings of the wrist's narrowest rows (seen edge-on, 1-3 px at 2.3 m), which
    # cuts that piece off the forearm (tuning seed 11's start pose at 2.4 m: hand pieces of 34-43
    # cells, 0.0025-0.0031 m^2, below the speck floor's 43 cells on alternate frames; the lower
    # arm's box then jumps 7-8 % of the image). Pieces of at least limb_piece_min_area_m2 at their
    # own depth (half of that half: a hand partly hidden by the thigh; 0.0014) may be attached
    # like any other component (adjacent, at an arm's depth); 0 disables it.
    # On (session 7), with the fragments' wrist rules (FragmentConfig): the start pose's lower-arm
    # boxes stop jumping (per-hold replay, init hold then the hold, frames off the median box by
    # > 2.5 %: tuning seed 11 hold 0 (2.4 m) left / right 52 / 111 -> 0 / 8 of 135, hold 24
    # 29 / 52 -> 2 / 0, hold 27 68 / 65 -> 1 / 0 of 165; seed 7 hold 23 (3.2 m) 1 / 0 of 165).
    # Session 6 left it off for what it exposed downstream, both fixed in trunks (TrunkConfig):
    # the hand behind the back it keeps, 0.30 m behind the chest, bent the chest's surface fit
    # (front_fit_trim_behind), and tuning seed 23 hold 8's right upper arm box, which already
    # jumped 8.3 % without it, ran down a 1-3 px column of the chest's flank (arm_open_px).
    # evaluate --poses 30 --seed 11 (paper row): level 83.3 -> 90.6 %, found 83.3 -> 88.9 %
    # (finer 87.5 %, kappa 0.825), 0 phantoms; --quick seeds 7 and 23: rows unchanged.
    limb_piece_min_area_m2: float = 0.0014
    # "Looks like a person" (metric extents of a component at its median depth):
    # visible area >= 0.10 m^2 (a torso 0.30 x 0.35 m seen at 1 m with the head cut off);
    # width 0.20-1.20 m (a 5th percentile hip breadth 0.29 m seen side-on ~0.2 m; arms out);
    # height >= min(person_min_height_m (a 1.45 m person with the feet hidden by a chair or
    # desk), fraction of the field of view's height at that depth)
    # (at 1 m the 43 deg Kinect v1 field sees only 0.79 m vertically).
    person_min_area_m2: float = 0.10
    person_min_width_m: float = 0.20
    person_max_width_m: float = 1.00
    person_min_height_m: float = 1.25
    person_min_height_fov_fraction: float = 0.6
    person_max_height_m: float = 2.30
    # ... but a person cut off by the image's top or bottom edge (close, or a camera pitched
    # up) need only show head and shoulders to the chest: 0.13 H + 0.18 H at H = 1.5 m.
    # "Cut at the bottom" = within border_margin_px of the bottom row, where the lowest ray at
    # the person's depth is > feet_cut_min_m above the floor (or, with no floor fitted, the
    # person is nearer than feet_cut_max_depth_m: a Kinect ~1.2 m high with its 43 deg field
    # sees the floor from ~2.6 m on).
    person_min_height_cut_m: float = 0.45
    # Among several person-like components, a person has a head: the top head_top_m (crown to
    # brow, ~0.12 m: head height 0.13 H at H = 1.75 m, Drillis & Contini 1966) is at most
    # head_top_max_width_m wide (median width of those rows, pixels counted, not extent):
    # ANSUR II head breadth 95th pct 0.165 m plus a hand resting on it (hand breadth 95th pct
    # 0.097 m) and a forearm edge, with margin.
    # A cabinet, bookshelf or chair back cut by the image's lower edge is as wide at its top as
    # below (>= 0.45 m). Not tested when the top is cut off by the image's upper edge.
    head_top_m: float = 0.12
    head_top_max_width_m: float = 0.36
    # With a fitted floor: the top of a person is >= 1.2 m above it (a 1.45 m adult seated on
    # a chair: sitting height 0.52 H + seat 0.45 m; standing: >= 1.45 m). Tables, sofas and
    # chairs are lower.
    person_min_top_m: float = 1.2
    floor_spread_for_top_m: float = 0.6  # only with a floor whose tilt is known (FloorConfig)
    # ... and only where the floor was seen: a plane fitted on a strip 2.7-3.6 m out, tilted by a
    # few degrees within its fit's ambiguity, is off by tens of cm extrapolated to a person at
    # 1.5 m. The component must be at most this much nearer than the floor's nearest support.
    floor_top_extrapolation_m: float = 0.5
    border_margin_px: int = 16
    feet_cut_min_m: float = 0.10
    feet_cut_max_depth_m: float = 2.6
    # Not flat: the 90th percentile of the component's distances from its best-fit plane must
    # exceed max(flat_min_m, flat_sigmas x (axial noise + disparity step)). A person's head,
    # chest, arms and legs are 5-15 cm apart in depth and the trunk is rounded; a cabinet or
    # door front is a plane (the 90th percentile of |noise| is 1.6 sigma).
    flat_min_m: float = 0.025
    flat_sigmas: float = 2.0
    # Floor removal: points within floor_tol_m of the floor plane (2.5 x sigma at 4 m plus a
    # disparity step) belong to the floor, not to the feet standing on it.
    floor_tol_m: float = 0.06
    # Background model (optional): a pixel is background when it is no more than
    # background_tol_m in front of the recorded empty-scene depth.
    background_tol_m: float = 0.10
    # Components are labelled on a grid downsampled by this factor (exactness not needed to
    # find people; the mask is then refined at full resolution by depth agreement).
    downsample: int = 2
    # ... and the person then grown at full resolution by the same edge rule: full-resolution
    # pixels connected to the person's silhouette through neighbours on one surface (steps
    # below the edge threshold above) are the person's. A hand or forearm seen edge-on is
    # 0.03-0.05 m thick (ANSUR II hand thickness ~0.03 m, forearm ~0.07 m): 4-8 px at 2-3 m,
    # i.e. 2-4 cells of the downsampled grid, which its edge test erodes away depending on
    # the depth noise (tuning seed 17: a hanging hand present on alternate frames). The growth
    # looks up to grow_margin_m beyond the silhouette's box: a hand's length, 0.108 H at
    # H = 1.75 m (Drillis & Contini 1966) ~0.19 m, projected at the person's depth.
    # OFF by default for now (session 5): on, it keeps the hand on every frame and tuning seed
    # 17's start-pose holds 0, 6, 24, 30 are found (29 -> 31 of 36: scripts/diagnose_holds.py
    # --seed 17 --poses 30), but holds whose arm labels already flicker left/right were then
    # lost on seeds 7 / 23 (evaluate --quick: found 83.3 -> 75.0 %, 100 -> 75 %, 1 phantom;
    # as an addition to the refined silhouette: seed 23 100 -> 83.3 %, 1 phantom). With only
    # limb ends added (limb_end_band_px below): seed 7 unchanged (100/100/1.000/83.3 %, every
    # IoU), seed 23 found 100 -> 91.7 % and 1 phantom: hold 8 (hand_on_head_other_behind) is
    # lost although its foreground is identical on every held frame -- the start pose's kept
    # hands move the initialisation's heights by ~5 mm (vertical from the init pose), and
    # the right upper arm's box, which already jumps 8.3 % once in that hold without the
    # growth, then breaks the static pose's run (scripts/diagnose_holds.py --seed 23).
    grow_full_resolution: bool = False
    grow_margin_m: float = 0.19
    # ... and of what the growth adds, only the limb ends: pixels more than limb_end_band_px
    # beyond the refined silhouette (with the band pixels within that width of them, which join
    # them to it). Within the band the growth only moves the silhouette's border by a pixel
    # here and there (a Kinect v1 edge's mixed pixel, ~1 px, plus the coarse grid's cell, ds
    # px, that the refinement's edge test quantises to), which moved the upper arms' boxes by
    # 7-8 % from frame to frame (session 5, tuning seed 23). 0: ds + 1.
    limb_end_band_px: int = 0


@dataclass(frozen=True)
class FloorConfig:
    """Floor-plane RANSAC (docs/nisa_definitions.md: the vertical from the floor plane)."""

    rows_fraction: float = 0.35  # candidate points from the lowest 35 % of image rows
    low_points_per_column: int = 3  # half the hypotheses from each column's lowest points
    grid_step_px: int = 6
    iterations: int = 120
    inlier_tol_m: float = 0.03  # ~2 x axial noise at 3 m
    min_inliers: int = 60
    # The floor's normal is within max_tilt_deg of camera -y: a robot-mounted Kinect is pitched
    # or rolled by a few degrees (a robot mounts it level; its tilt motor reaches +-27 deg but a
    # camera tilted that far no longer sees a person whole at 1-3.5 m).
    max_tilt_deg: float = 15.0
    # At most this fraction of the candidate points may lie more than below_margin_m below the
    # floor (~5 x the axial noise at 4 m; Kinect noise and edge pixels put ~0.5 % that low).
    max_below_fraction: float = 0.01
    below_margin_m: float = 0.15
    # The floor defines the vertical only if its supporting points span >= this in depth
    # (a thin far strip pins the height there but leaves the tilt to +-5 deg or worse).
    min_spread_for_vertical_m: float = 0.6
    # RANSAC hypotheses with at least this share of the best inlier count explain the data
    # equally well (inlier counts jitter by a few % with the sensor noise); the levellest wins.
    near_best_fraction: float = 0.9
    min_camera_height_m: float = 0.4  # the floor is at least this far below the camera
    max_camera_height_m: float = 2.5
    seed: int = 0
    # Least-squares refinement on the chosen hypothesis's inliers (re-selected each round):
    # up to this many rounds, each turning the plane by at most refine_max_deg. Two rounds of
    # at most 3 deg left the levellest-in-camera choice's bias in: on 90 synthetic frames
    # (default scene + evaluation seeds 7, 23, 42; cameras pitched up 2-7 deg, the floor often
    # only a strip 4 m out) up_cam was off by median 3.05 deg (45 frames > 3 deg); with 6
    # rounds of <= 8 deg, median 0.55 deg, p90 2.3 deg, 6 frames > 3 deg, camera height p90
    # error 0.33 -> 0.16 m (more rounds or larger steps change nothing; it converges).
    refine_iterations: int = 6
    refine_max_deg: float = 8.0
    # ... unless the chosen plane's inliers span less than refine_min_spread_m in depth (5-95 %):
    # a camera pitched up 5-6 deg in a room 3.5 m deep sees 0.15-0.22 m of floor; within that
    # strip the disparity steps (3.5 cm at 3.5 m) leave the tilt to chance, and full rounds
    # moved it from 1 deg off to 4-9 deg off (evaluation seed 3) where strips of 0.3-0.5 m
    # came from 3-8 deg to 0.1-3 deg (seeds 7, 23, 42, 50). On such a thin strip the plane
    # keeps the levellest hypothesis with the small correction it always had (2 rounds of
    # <= 3 deg); its tilt is not trusted anyway (min_spread_for_vertical_m).
    refine_min_spread_m: float = 0.3
    thin_refine_iterations: int = 2
    thin_refine_max_deg: float = 3.0
    # Carrying the plane across frames (foreground.track_floor): the robot's Kinect is fixed
    # while a session runs, so a fit is kept for refit_after_s of source time (a fresh fit a
    # second catches a slow change at ~0.1 ms a frame amortised), and refused at once when
    # fewer than recheck_min_fraction of its supporting pixels with a reading still lie within
    # inlier_tol_m of it (measured on the default and evaluation synthetic scenes, 1-25 frames
    # after the fit: 0.92-1.0 of them with a static camera; <= 0.05 after a 1 deg re-pitch,
    # <= 0.21 after a 5 cm height change; a 1 deg roll keeps 0.55-0.85 and waits for the
    # schedule). A person on the supporting floor covers pixels: a refit when over half.
    refit_after_s: float = 1.0
    recheck_min_fraction: float = 0.5
    # Walls are vertical (gravity): the floor's normal is perpendicular to the normal of the
    # largest vertical plane in view. A floor seen only as a strip meeting the walls leaves its
    # pitch to the data's noise: a plane through the wall-floor junction line, tilted by up to
    # max_tilt_deg, fits as many points as the floor (on tuning seeds 1-12, 7 of 12 rooms were
    # fitted 5-12 deg off, camera height off by up to 0.7 m). With wall_reference on, the
    # floor hypotheses and their refinement keep their normal perpendicular to the wall's: the
    # largest plane (inliers within inlier_tol_m plus one disparity step at their depth,
    # ForegroundConfig's Kinect model) among wall_iterations local 3-point hypotheses
    # (points within wall_neighbourhood_px of each other, so the three lie on one surface) on
    # a wall_grid_step_px grid of the whole image, whose normal is within max_tilt_deg of the
    # camera's horizontal plane, from readings nearer than wall_max_depth_m (the Kinect v1's
    # 4 m working range less its 3 sigma + one disparity step there, ~0.2 m: readings at the
    # range limit pile up at one depth). It counts only with >= wall_min_fraction of the whole
    # grid's points (readings or not) and an extent of >= wall_min_width_m x wall_min_height_m (wider than a person
    # with arms akimbo, ~0.9 m; so a person's front is never the reference).
    wall_reference: bool = True
    wall_grid_step_px: int = 8
    wall_iterations: int = 120
    wall_neighbourhood_px: int = 48
    wall_min_fraction: float = 0.12
    wall_max_depth_m: float = 3.8
    wall_min_width_m: float = 1.0
    wall_min_height_m: float = 0.8


@dataclass(frozen=True)
class InitialisationConfig:
    """Paper II-C, the start pose (standing facing the robot, arms hanging) and stature."""

    # Robust top of head: the head_top_rank-th highest of the person's points (a few stray
    # edge readings above the crown are ignored; 10 points ~ a 3x3 patch).
    head_top_rank: int = 10
    lowest_point_percentile: float = 0.5
    # Arms hanging: each lower arm's major axis within this angle of the vertical; facing: a
    # Case 1 head region near the top of the person, between the two lower arms.
    arm_max_tilt_deg: float = 30.0
    head_max_below_top_m: float = 0.25  # head region centre at most this far below the head top
    # The feet must be in view (or the floor fitted) to measure stature: the foreground may
    # not touch the image's bottom rows unless the floor plane is known.
    bottom_margin_px: int = 3
    # Holding the pose: confirmed after hold_s of source time (issue: within 3 s), while the
    # head moves less than hold_motion_m and the depth less than hold_depth_m.
    hold_s: float = 1.0
    hold_motion_m: float = 0.08
    hold_depth_m: float = 0.15
    # A hold in progress survives frames without a usable start pose for up to this long (a
    # foreground dropout or a skin region flickering at the noise threshold; ours).
    hold_gap_s: float = 0.4
    # A new person: the foreground's depth jumps by more than new_person_depth_m, or its
    # lateral position by more than new_person_lateral_m, between consecutive frames
    # (faster than walking: 1.5 m/s over a 33 ms frame is 0.05 m), or it is lost longer than
    # lost_s.
    new_person_depth_m: float = 0.5
    new_person_lateral_m: float = 0.4
    lost_s: float = 2.0
    # ... but a jump is a new person only when the foreground elsewhere shows the start pose
    # (from its second frame there), or after lost_s; anything else is the foreground picking
    # something else (tuning seed 11: a cabinet 1.4 m to the side, for single frames and for
    # whole holds at 2.9-3.5 m), and the person stays initialised ("done" for
    # new_person_confirm_s, then "lost"). A foreground back at the person's place within
    # new_person_confirm_s of a jump was a glitch, and the person's initialisation returns;
    # after a longer jump they must be re-identified. The start pose's hold begins as soon as
    # it is seen (tuning seed 23: waiting 0.5 s first cost person 2's 5 s start-pose hold).
    new_person_confirm_s: float = 0.5
    # ... if the foreground's top is then within new_person_top_m of the person's own top just
    # before the jump (a crown moves ~1-2 cm in a still pose; statures of two adults differ by
    # more: tuning seed 11's person 2, 1.87 m, stepped in where person 1, 1.75 m, stood).
    new_person_top_m: float = 0.06
    # Re-identification (reidentify.py) after a loss longer than lost_s, or after a jump that
    # was no glitch: the person in view is the one initialised before when their top lies
    # within [-reid_top_below_m, +new_person_top_m] of their start pose's head top (leaning
    # forward 20-30 deg lowers the crown of a 1.5-1.95 m person by 0.06-0.15 m: H x (1 - cos)),
    # the skin near the top is within the face's skin model (SkinConfig.face_model_sigmas), and
    # the shirt's (and trousers') median r, g lie within reid_clothes_rg of the start pose's
    # (ours: 3 x the clothes' noise floor clothes_min_separation_rg, for the shading's and the
    # arms' share of a band's median); any of them clearly different is another person. And
    # the place must be reachable: within new_person_lateral_m + reid_walk_speed_mps x the time
    # since last seen (1.5 m/s, a brisk walk; Bohannon 1997, comfortable gait 1.3-1.5 m/s).
    reid_top_below_m: float = 0.15
    reid_clothes_rg: float = 0.018
    reid_walk_speed_mps: float = 1.5
    # Upright body axis fallback: accept the init-pose axis as vertical only if within this
    # angle of camera -y.
    body_axis_max_tilt_deg: float = 35.0
    # The start pose's body axis (no floor for the vertical) through the centres of the
    # silhouette rows' sections (initialisation.section_centre_axis), each at the depth where
    # the line of sight grazes it, instead of the principal axis of the visible front surface.
    # OFF by default, pending two knife-edge holds and the lean's own bias. Measured (tuning
    # seeds 1-12, 23, two frames of each of 2 start poses, 42 frames with the body axis as the
    # vertical): pitch error -0.81 deg mean (|.| 0.81) -> +0.08 (|.| 0.39), roll |.| 0.19 ->
    # 0.14; the constructed person 1.8-3.2 -> 0.3-1.0 deg. But evaluate.py --quick, paper row:
    # seed 7 100/100 %/1.000/91.7 % -> 90.0/90.0 %/0.841/83.3 % (crossed_front hold 9 at 2.0 m
    # lost to box jitter; hands_behind_leaning_forward hold 11 lower trunk yaw -0.9 true reads
    # -5.9), seed 23 91.7/91.7 %/0.846/100 % -> 90.9/90.9 %/0.841/91.7 % (hold 8, the
    # hand_on_head hold whose upper-arm box is known to split on a 5 mm change, lost; one lean
    # wrong). The lean from the trunk centres reads +2.8 to +3.7 deg forward on every upright
    # start pose with the old vertical (its -0.8 deg pitch error hid ~1 deg of that): with the
    # true vertical, upright holds come nearer the 5 deg upright limit.
    body_axis_section_centres: bool = False
    # Ours: the outer
    # body_axis_edge_share of each run's pixels either side give that depth (their mean; a
    # run of the 8-px minimum still has 1 px a side); runs shorter than body_axis_min_run_px
    # are a few mixed pixels or a finger, not a section; every body_axis_row_step-th row (2:
    # the person's points are sampled so too, person_points). Rows farther from the line than
    # body_axis_trim_mads x the residuals' MAD (x 1.4826, a normal's sigma) + body_axis_trim_floor_m
    # (Kinect v1 depth quantisation at 2-3 m, ~1 cm: kinect_noise) are dropped before refitting.
    body_axis_edge_share: float = 0.15
    body_axis_min_run_px: int = 8
    body_axis_row_step: int = 2
    body_axis_min_rows: int = 20
    body_axis_trim_mads: float = 3.0
    body_axis_trim_floor_m: float = 0.01
    # The floor's normal and the standing person's body axis agree to within this; beyond it
    # the floor fit is not trusted for the vertical. Synthetic people: <= 1.4 deg (front-surface
    # principal axis, before the section-centre axis).
    floor_axis_max_deg: float = 5.0
    # The chest's half-breadth, measured in the start pose (Initialisation.chest_half_breadth_m,
    # the upper trunk's lateral limit in segmentation): the person's half-width in a band
    # +-chest_band_half_m about chest height (nipple line 0.720 H, Drillis & Contini; 0.70 H
    # keeps the band below the armpits) minus one hanging upper arm's diameter (ANSUR II
    # biceps circumference ~ 0.30 m / 1.70 m -> 0.054 H). Outside the plausible range (half of
    # chest breadth 0.174 H x 0.75-1.4, slim tall to heavy builds) it is not used.
    chest_band_ratio: float = 0.70
    chest_band_half_m: float = 0.02
    upper_arm_diameter_ratio: float = 0.054
    chest_half_breadth_ratio_range: tuple[float, float] = (0.065, 0.12)
    # The shoulder line in the start pose (where a skin-coloured shirt's region is cut to find
    # the face): the first silhouette row wider than any head with hair (head breadth <= 0.165 m,
    # ANSUR II 99th pct, plus ~0.05 m of hair) and narrower than any adult's shoulders
    # (biacromial breadth >= 0.33 m, 1st pct female, Gordon et al. 2014).
    shoulder_min_width_m: float = 0.26
    # The start pose of a person whose shirt has the skin's own chromaticity (beige, salmon;
    # or no shirt): face cut from the shirt at the shoulder line, lower arms as the skin below
    # the elbow beside the hips. False: such a person does not initialise (the paper's
    # behaviour: its skin step assumes clothes of other colours). Off by default until the
    # segmentation separates such a shirt from the head and arms in later frames: on, seed 7's
    # skin-shirted person initialises but then segments badly (session 3, init engineer's
    # report: found 50 -> 58 %, level 100 -> 86 %, head IoU .97 -> .37). A shirt whose rg differs
    # from the face's by >= clothes_min_separation_rg no longer needs it: it gets a clothes model
    # (clothes_* below) and is not skin at initialisation nor later (seed 7 found 50 -> 83 %).
    skin_coloured_clothes: bool = False
    # Stature when the floor plane is not trusted (initialisation._floor_height): a far floor
    # strip counts only as a horizontal surface (its lowest points spread over at least
    # floor_strip_min_spread_m of horizontal distance: 0.3 m is ~6 rows of floor at 4 m with
    # the Kinect's 43 deg vertical view) that lies below every visible point of the person
    # (to within floor_below_person_tol_m: twice the axial noise at 3 m, Khoshelham & Elberink 2012).
    floor_strip_min_spread_m: float = 0.3
    floor_below_person_tol_m: float = 0.03
    # A forearm found beside a skin-coloured shirt starts at most sleeve_below_elbow_ratio x H
    # below the elbow (a long sleeve ends ~ 0.1 upper-arm lengths past it: 0.02 H; 0.05 H with
    # the trunk's sway and the cut's blur).
    sleeve_below_elbow_ratio: float = 0.05
    # Following a hanging hand down to its fingertips: a gap of up to wrist_gap_px rows in the
    # skin (a narrow or shaded wrist, a watch strap) is bridged.
    wrist_gap_px: int = 4
    # Clothes near the skin's colour (skin.with_clothes_model): in the start pose the shirt is
    # sampled on the trunk between clothes_band_ratios x H (0.65-0.78 H: below the collar and the
    # neck's skin at >= 0.82 H, above the elbows at 0.630 H, Drillis & Contini), the trousers on
    # the thighs between trousers_band_ratios x H (0.40-0.50 H: below the crotch ~0.52 H, above
    # the hanging fingertips at 0.377 H), both within clothes_half_breadth_ratio x H of the face's
    # centre line (half the chest breadth 0.174 H, x 0.8: the hanging arms, bare when
    # sleeveless, lie outside). A garment gets a model when at least clothes_min_skin_fraction
    # of its pixels there pass the person's skin test (it would be skin, or speckle, in every
    # later frame) and its median r, g lies at least clothes_min_separation_rg from the face's
    # (3 sigma of a 3 x 3 mean's sensor noise at mid brightness, SkinConfig.clothes_mean_px:
    # nearer, skin and garment cannot be told apart, and bare skin there is never a garment).
    clothes_band_ratios: tuple[float, float] = (0.65, 0.78)
    trousers_band_ratios: tuple[float, float] = (0.40, 0.50)
    clothes_half_breadth_ratio: float = 0.07
    clothes_min_skin_fraction: float = 0.1
    clothes_min_separation_rg: float = 0.006


@dataclass(frozen=True)
class SkinConfig:
    """Paper II-D-1, the Chai & Ngan (1999) YCbCr skin map."""

    cb_min: int = 77
    cb_max: int = 127
    cr_min: int = 133
    cr_max: int = 173
    open_px: int = 3  # light clean-up: 3x3 opening removes isolated pixels
    close_px: int = 3  # 3x3 closing fills pinholes left by specular highlights
    # Person-adapted skin (ours; the adaptive face-colour model of Yang, Lu & Waibel 1998,
    # "Skin-color modeling and adaptation", ACCV): a pixel must also lie within
    # face_model_sigmas (Mahalanobis) of the face's normalised chromaticity (r, g) measured at
    # initialisation (skin.face_skin_model). One person's skin under one light has one r, g
    # (shading scales R, G, B alike); a shirt whose shading dips into the fixed Chai & Ngan box
    # mostly has other r, g. The face's spread gets a floor (face_model_floor_rg: 0.012, twice the
    # spread that 3 counts of sensor noise alone give r, g on a mid-bright face pixel:
    # 0.82 x 3 / (R+G+B ~ 400) = 0.006) so a small, evenly lit face does not make it brittle,
    # and each pixel's test is widened by its own sensor noise (pixel_noise_counts per channel,
    # ~2-3 counts for the Kinect's 8-bit colour camera) carried into r, g: dark pixels have
    # noisy chromaticity.
    face_model_sigmas: float = 3.0
    face_model_floor_rg: float = 0.012
    pixel_noise_counts: float = 3.0
    face_model_min_px: int = 40
    # The face's covariance from its inner face_model_keep fraction (by Mahalanobis distance
    # after a first estimate): eyes, lips, brows and hair at the rim would widen it.
    face_model_keep: float = 0.9
    # With clothes models (skin.with_clothes_model: the person's garments measured at
    # initialisation), skin vs garment is decided on each pixel's clothes_mean_px-square mean
    # colour: a 3 x 3 mean has a third of one pixel's chromaticity noise (0.006 -> 0.002 at mid
    # brightness, see face_model_floor_rg), below a beige shirt's distance from the skin (~0.012,
    # tuning seed 17). 5 x 5 removes more of dark trousers' speckle but its means at the face's
    # rim mix in the background and thin the face (tuning seed 1 person 3: head -> lower arm).
    clothes_mean_px: int = 3


@dataclass(frozen=True)
class TableIConfig:
    """Paper Table I thresholds as physical sizes; pixels = size x f^2 / z^2 (areas) or x f / z.

    Each number is derived from anthropometry.py (see the expressions in the defaults).
    """

    # n = N_Amin: smaller than the smallest lower arm (0.85 x 0.10 x 0.045 m = 0.0038 m^2) is
    # noise (eq. (4) lower bound and the paper's "N_i < n").
    noise_area_m2: float = round(_ARM_FILL * _LAL.low * _LAB.low, 4)
    # eq. (1): head skin ellipse pi/4 b l over the b, l ranges: 0.013-0.045 m^2.
    head_area_min_m2: float = round(_ellipse_area_m2(_H.low, _A.low), 4)
    head_area_max_m2: float = round(_ellipse_area_m2(_H.high, _A.high), 4)
    # eq. (2): head outline (Ramanujan) 0.41-0.82 m, x 0.90 smooth / x 1.30 ragged (hair, ears).
    head_perimeter_min_m: float = round(_P_SMOOTH * _ellipse_perimeter_m(_H.low, _A.low), 3)
    head_perimeter_max_m: float = round(_P_RAGGED_HEAD * _ellipse_perimeter_m(_H.high, _A.high), 3)
    # eq. (3): the most elongated head region is a narrow face on a long neck, b/l = 0.37
    # (0.12 m face breadth over 0.32 m chin-to-hairline plus neck); a hanging lower arm has
    # b/l < 0.25 (e > 0.97).
    head_eccentricity_max: float = round(math.sqrt(1 - 0.37**2), 3)
    # eq. (5): lower arm outline 2 (l + b) over 0.29-1.40 m (x 0.90 smooth / x 1.10: the PCL
    # frame's bare forearms measure P = 1.06 x 2 (l + b)); P_LAmin < P_Hmin and P_LAmax > P_Hmax
    # as the paper requires.
    lower_arm_perimeter_min_m: float = round(_P_SMOOTH * 2 * (_LAL.low + _LAB.low), 3)
    lower_arm_perimeter_max_m: float = round(_P_RAGGED * 2 * (_LAL.high + _LAB.high), 3)
    # eq. (4) upper bound: the paper bounds a lower arm by N_Hmin; a bare forearm + hand can be
    # larger than a small face (0.85 x 0.60 x 0.10 = 0.051 m^2), so we bound it by its own
    # maximum. Case 1 is tested first, so head-like regions are still heads.
    lower_arm_area_max_m2: float = round(_ARM_FILL * _LAL.high * _LAB.high, 4)
    # eq. (7): crossed arms = two forearms between the elbows, the hands tucked against the
    # upper arms: each visible over at most chest breadth + a forearm breadth (0.174 H + 0.10
    # = 0.40 m at H = 1.75 m) x 0.09 m, fill 0.85: 2 x 0.85 x 0.40 x 0.09 = 0.061 m^2, +20 %
    # (taller people, pixel rounding at range).
    crossed_area_max_m2: float = 0.075
    # eq. (8): the paper's lower bound is P_LAmax, which presumes a lower arm's outline is
    # always shorter than crossed arms'. With bare forearms up to 0.6 m it is not (a 0.55 m
    # forearm's outline, 1.4 m, exceeds that of two crossed 0.35 m forearms, ~1.3 m), so the
    # bound is the crossed arms' own minimum: two 0.20 m forearm pieces crossing, outline
    # ~ 2 x 2 (0.20 + 0.09) x 0.9 = 1.0 m. Upper: 2 x 2 (0.40 + 0.10) x 1.3 = 2.6 m.
    crossed_perimeter_min_m: float = 1.0
    crossed_perimeter_max_m: float = 2.6
    # eq. (9): crossed forearms form a band at least as elongated as a head region (e > e_Hmax
    # per the paper) but never a line.
    crossed_eccentricity_max: float = 0.995
    # eq. (10): two touching = head + a lower arm, or two lower arms: at most N_Hmax + one
    # lower arm max, or two lower arms, max(0.045 + 0.051, 2 x 0.051) ~ 0.10 m^2, +20 % for a
    # hand that also bares some wrist/elbow: 0.12 m^2.
    touching_area_max_m2: float = 0.12
    # eq. (11): the paper has P_Tmin > P_CAmax; as for eq. (8), the anthropometric outline ranges
    # overlap, so the bound is the touching pair's own minimum: a small face and a hand,
    # P_Hmin + P_LAmin ~ 0.63 m, and at most the head's and a lower arm's outlines together,
    # 1.07 + 1.54 = 2.6 m, +60 % for the concave outline around the contact: 4.2 m.
    touching_perimeter_min_m: float = 0.0  # set in __post_init__ to P_Hmin + P_LAmin
    touching_perimeter_max_m: float = 4.2
    # Table I leaves gaps: a region failing eqs. (1)-(12) is Case 4 only if it is at least
    # N_CAmax (two lower arms' worth: room for a head and two lower arms); a smaller one
    # bigger than a head (it failed eq. (8)/(9), e.g. a round head + forearm) is taken as Case
    # 3b; one no bigger than a head is the part its elongation says. (Our addition: the
    # paper's "Case 4 otherwise" assumes its tuned constants leave no such gap.)
    case4_min_area_m2: float = 0.0  # set in __post_init__ to crossed_area_max_m2

    def __post_init__(self) -> None:
        if self.touching_perimeter_min_m <= 0:
            object.__setattr__(self, "touching_perimeter_min_m",
                               round(self.head_perimeter_min_m + self.lower_arm_perimeter_min_m, 3))
        if self.case4_min_area_m2 <= 0:
            object.__setattr__(self, "case4_min_area_m2", self.crossed_area_max_m2)


@dataclass(frozen=True)
class SeparationConfig:
    """Paper II-D-1, separating Cases 3a, 3b and 4 (3b after McColl, Zhang & Nejat 2011 [11])."""

    contour_step_px: int = 3  # boundary points every 3 px for the Delaunay triangulation
    # A neck is only searched where both sides keep at least this share of the region's area
    # (the tips of a region are always narrow, they are not necks).
    min_side_fraction: float = 0.15
    # Outline curvature is measured over +-notch_span_px (a wrist-to-forearm taper is gentler
    # than that; a notch where a hand meets a face is sharper); a neck's two ends must turn
    # inwards by at least min_neck_concavity radians together (~35 deg).
    notch_span_px: int = 9
    min_neck_concavity: float = 0.6
    cut_thickness_px: int = 2
    # Far away, two crossed forearms (0.2-0.4 m visible each) are no bigger than one bare
    # forearm, so Table I alone calls them Case 2. A lone lower-arm region lying across the body
    # -- wider than tall and reaching at least crossed_straddle_m past the midline on both
    # sides -- with no other lower arm in view is taken as Case 3a (ours; a forearm hanging
    # at the side never crosses the midline, and a hand on the other elbow leaves that arm's
    # lower arm in view).
    crossed_straddle_m: float = 0.10
    # Case 3a refined (separation.split_crossed, ours): each forearm is a straight strip of
    # 2 x crossed_strip_half_width_m, the mid forearm breadth (0.07-0.08 m, anthropometry
    # LOWER_ARM_SKIN_BREADTH_M); strip directions searched every crossed_angle_step_deg (PCA
    # refines the line after). A remainder below crossed_min_rest_fraction of the region is
    # not a second forearm (then the paper's major-axis cut is kept).
    crossed_strip_half_width_m: float = 0.04
    crossed_angle_step_deg: float = 3.0
    crossed_min_rest_fraction: float = 0.2
    crossed_refine_iterations: int = 6  # two-line k-means steps after the strip fit
    # Left/right of the two crossed forearms: who holds the region's extreme ends, the outer
    # crossed_end_fraction of its pixels on each side (separation._end_reach; the ends are the
    # hands, ~0.1-0.2 m of a 0.5-0.8 m wide region of two forearms).
    crossed_end_fraction: float = 0.1
    # Upper-arm skin below a short sleeve joined to the forearm (separation.trim_upper_arm_skin,
    # ours): cut at the elbow's neck when the piece at the elbow end is at most
    # upper_arm_max_fraction of the region and upper_arm_skin_max_m long (half the upper arm,
    # anthropometry UPPER_ARM_LENGTH_RATIO 0.186 H at H = 1.75 m: a sleeve ending half-way); necks
    # are searched where both sides keep upper_arm_min_side_fraction of the area. The piece must
    # not hang below the rest (the upper arm runs up from the elbow to the shoulder; a forearm
    # bent down from a hand laid on the head is kept whole).
    # A Case 3b region away from the head (no piece of it near where the head is) with a head
    # elsewhere is two lower arms touching (hands clasped): a person's two lower arms are the
    # same size, so it is cut at the neck dividing it most evenly (ours; II-E needs the same cut
    # on every frame of a still pose, and several necks of about the same concavity competed).
    two_arms_even_split: bool = True
    # ... "away from the head" also when a Case 1 region no bigger than a head scores better
    # than every piece by away_head_margin in separation._headness (1 = a quarter metre nearer
    # the expected head, more than any shape difference): the head is that one. A Case 1 region
    # too big for a head that is away so is two lower arms touching too (tuning seed 11 hold 3,
    # hands clasped at 2.2 m: the V of both forearms passes eqs. (1)-(3), and its best neck went
    # from an elbow's sleeve edge to the hands' meeting between frames). 0 = the distance alone.
    away_head_margin: float = 1.0
    # Two lower arms touching away from the head are split as two straight forearm strips
    # (separation.split_crossed, Case 3a's refined method), not at the most even neck: clasped
    # forearms in a V with the hands below the apex gave the Delaunay path's ends at either
    # elbow or at the hands, so the necks on it changed between frames (tuning seed 11 hold 3;
    # seeds 7 hold 2 and 11 hold 3 lower-arm IoU .69/.62 and .39/.48 -> .83/.82 and .79/.78).
    # False = the most even neck. The strips' axes are found on a regular subsample of at most
    # two_arms_fit_max_points pixels (a 16 px forearm strip keeps > 100 points of each forearm;
    # a 1.4 m clasped region has ~12700 pixels), every pixel then assigned to the nearer one.
    two_arms_strips: bool = True
    two_arms_fit_max_points: int = 2000
    # Those two strips are crossed forearms (sided by who holds each end, as Case 3a) when both
    # are wider than tall and the narrower one's columns lie at least two_arms_overlap_crossed
    # within the other's:
    # stacked across the body, each hand past the other's elbow (a hand grasping the other
    # elbow: tuning seed 7 hold 5, both sides swapped on 165/165 frames by "the more lateral
    # end is the elbow"). Hands clasped in front meet at the midline from elbows on either side:
    # their column ranges share about the hands' breadth (~0.1 of 0.45 m: under a quarter); one
    # across the belly and one hanging to meet it is taller than wide. 0 = off.
    two_arms_overlap_crossed: float = 0.5
    # A Case 3b region reaching the head whose head piece is larger than any head (head_max_*)
    # or whose lower-arm piece is larger than any lower arm (TableIConfig.lower_arm_area_max_m2)
    # holds three parts: it is cut once more, as Case 4 (ours; see separation.separate_regions).
    case_4_from_3b: bool = True
    # Left/right of two lower arms when exactly one reaches the head (within hand_at_head_gap_m
    # of the head's pixels: the cut between them, a few pixels of skin-map noise): its elbow is
    # its end away from the head, on its own side; the other forearm takes the other side (ours;
    # separation.separate_regions).
    hand_at_head_sides: bool = True
    hand_at_head_gap_m: float = 0.02
    # ... unless that end lies in front of the chest -- within the smallest chest's half
    # breadth of the midline (anthropometry CHEST_BREADTH_RATIO 0.174 H / 2 at STATURE_MIN_M
    # 1.40 m = 0.12 m), where a forearm raised to the chin can bring its elbow from either side
    # -- and the other forearm's elbow end lies beside the chest: then that one decides (ours).
    hand_at_head_elbow_outside_m: float = round(0.5 * anth.CHEST_BREADTH_RATIO * anth.STATURE_MIN_M, 3)
    # ... and when an end of the other forearm lies within hand_at_head_support_gap_m of that
    # elbow end (ends are means of the extreme 5 % of pixels: a hand holding the elbow lies
    # within a hand's breadth, _LAB.high, of it), the other hand holds that elbow (Fig. 4a): the
    # other forearm's far end is its elbow and decides (ours).
    hand_at_head_support_gap_m: float = _LAB.high
    upper_arm_trim: bool = True
    # The elbow's neck is looked for among chords whose both ends lie within
    # upper_arm_neck_reach_m of the elbow end (below), not as the region's best neck checked
    # afterwards for lying there: hands clasped in front (tuning seed 7 hold 2) have necks at
    # the wrists and where the hands meet about as concave as the elbow's, and the best one
    # moved between them frame to frame (session 6; False = the region's best neck).
    upper_arm_neck_at_elbow: bool = True
    # ... and that neck is a joint's notch: both chord ends turning inwards by at least
    # upper_arm_min_neck_concavity radians together (~70 deg), not min_neck_concavity's 35 deg
    # (a squared forearm end or a taper measured 0.6-0.9 and was cut on some frames of a still
    # pose only -- tuning seed 11 hold 13, 50 of 220 tries; sleeve-edge and elbow notches
    # measured 1.5-3.8 on seed 7 hold 2 and seed 11 hold 3). 0 = min_neck_concavity.
    upper_arm_min_neck_concavity: float = 1.2
    upper_arm_min_side_fraction: float = 0.05
    upper_arm_max_fraction: float = 0.4
    upper_arm_skin_max_m: float = round(0.5 * anth.UPPER_ARM_LENGTH_RATIO * 1.75, 3)
    # A piece that short (its ends are means of its extreme 5 % of pixels, so its true extent is
    # within upper_arm_skin_max_m / 0.9) and at most an upper arm broad (LOWER_ARM_SKIN_BREADTH_M
    # high) lies within upper_arm_neck_reach_m of the region's elbow end, and so do both ends of
    # the elbow neck's chord: a region with no neck there is not triangulated (speed only; the
    # cut is the same).
    upper_arm_neck_reach_m: float = round(math.hypot(upper_arm_skin_max_m / 0.9,
                                                     anth.LOWER_ARM_SKIN_BREADTH_M.high), 3)
    # A Case 1 region is more than a head (a hand on the head or at the cheek, the forearm
    # foreshortened) when its minimum-area rectangle is broader than head_max_breadth_m or
    # longer than head_max_length_m: the largest head skin region (anthropometry
    # HEAD_SKIN_BREADTH_M / _LENGTH_M high, 0.17 x 0.34 m) +30 % / +20 % for the ears and hair
    # edges, a tilted neck and pixel rounding at range. Then it is separated as Case 3b (ours).
    head_max_breadth_m: float = round(1.3 * _H.high, 3)
    head_max_length_m: float = round(1.2 * _A.high, 3)
    # A region reaching the head that holds the head and two lower arms (Case 4, Case 3b found
    # to be three parts, or Case 3a reaching the head: a hand at the chin on the other forearm,
    # Fig. 4a) is not cut at its Delaunay necks, which moved between chin, wrist, elbow and
    # sleeve edge frame to frame (session 6: 11-47 % of the region on tuning seed 7 hold 1):
    # the face is traced row by row from the forehead (head_rows.trace_face) and the rest is
    # split as two forearm strips (ours). The forehead band whose median column starts the
    # trace: head_rows_top_band_m (a hand at the chin lies > 0.1 m below the hairline). A row's
    # run under the face is the face while no broader than any head skin region (head_max_breadth_m)
    # and while neither edge jumps out by more than head_rows_edge_jump_m in one row: half a wrist's
    # breadth (_LAB.low / 2), which a forearm joining beside the face adds at once and a face's
    # own outline does not. The trace ends at the collar -- as far below the expected head skin
    # centroid (segmentation's expected_head_px, 0.09 H below the person's top) as the forehead
    # lies above it -- or at the longest head skin region (_A.high); a trace never broader than
    # a forearm (head_rows_min_breadth_m = _LAB.high) is not a face.
    head_rows: bool = True
    head_rows_top_band_m: float = 0.05
    head_rows_max_length_m: float = _A.high
    head_rows_edge_jump_m: float = round(0.5 * _LAB.low, 4)
    head_rows_min_breadth_m: float = _LAB.high
    # Runs of a row apart by at most head_rows_gap_px are one (a ragged skin-map outline: a
    # Kinect v1 colour/depth edge's mixed pixel on either side).
    head_rows_gap_px: int = 2
    # The rest is two forearm strips (separation._two_forearms: crossed_strip_half_width_m
    # each); a pixel farther from both axes than head_rows_strip_reach half-breadths (a hand
    # seen flat is 0.10 m broad against the strip's 0.08 m: 1.25; + a Kinect edge pixel) is no
    # lower arm.
    head_rows_strip_reach: float = 1.5


@dataclass(frozen=True)
class TrunkConfig:
    """Paper II-D-2, trunks, upper arms and lower body."""

    # Lateral half-width of the trunks about the trunk's midline, as a fraction of stature:
    # upper trunk half chest breadth 0.174 H / 2 (Drillis & Contini via Winter) plus 5 % for
    # heavier builds. Turning does not widen it: a turned elliptic section (depth < breadth)
    # projects narrower, sqrt(b^2 cos^2 + d^2 sin^2) <= b. (Session 1 widened it by 20 %: the
    # hanging upper arms, which touch the chest's sides, were swallowed into the upper trunk,
    # unevenly -- start pose measured yaw 9.7 deg, lean back 9 deg.) Lower trunk half hip
    # breadth 0.191 H / 2 + 15 %.
    upper_trunk_half_width_ratio: float = round(anth.CHEST_BREADTH_RATIO / 2 * 1.05, 4)
    lower_trunk_half_width_ratio: float = round(anth.HIP_BREADTH_RATIO / 2 * 1.15, 4)
    # The trunk's midline is the line from the lower trunk's centre up to the neck (the head
    # skin's lowest neck_fraction of height): a lean or an arm beside the chest does not move
    # it, unlike the median of the band (which an upper arm pulls sideways).
    neck_fraction: float = 0.35
    # Points in front of the upper trunk's front surface are not trunk (arms across or in
    # front of the chest: nisa_definitions.md): the surface is a robust quadratic fit of depth
    # over (lateral, height); a pixel nearer than front_min_m + front_noise_sigmas x the
    # Kinect v1 depth noise sigma(z) = 1.5e-3 z^2 m (Khoshelham & Elberink 2012, Sensors 12)
    # goes to the upper arms. An upper arm lying on the chest stands ~ its diameter (0.054 H
    # ~ 0.09 m, ANSUR biceps girth) in front; the chest's own curvature off a quadratic < 2 cm.
    front_min_m: float = 0.035
    front_noise_sigmas: float = 2.0
    front_fit_iterations: int = 5
    # The surface is fitted on a lattice subsample of at most this many trunk points (all the
    # trunk's points are then tested against it): six coefficients from 1500 points with the
    # depth noise above (~6 mm at 2 m) fix the surface at the trunk's points to ~1 mm
    # (sigma sqrt(6 / n)), far inside the 3.5 cm threshold. (Session 2 used 3000-6000 points.)
    front_fit_max_samples: int = 1500
    # The refits leave out points more than front_fit_trim_m + 1 sigma(z) in front of the
    # current surface (the trunk's own scatter about a quadratic: chest curvature < 2 cm plus
    # the depth noise); only the final test uses the arm threshold above. Trimmed at the arm
    # threshold, arms covering a quarter of the chest (grasping an elbow, crossed) pulled the
    # first least-squares surface ~1-2 cm forward and kept themselves in: tuning seeds 7 and 23,
    # GT upper-arm pixels labelled upper trunk lay a median 4.2 cm in front of the chest's own
    # surface. evaluate --quick (paper segmentation): seed 7 upper-trunk agreement 90 -> 100 %,
    # level/finer/kappa/found unchanged (100/100/1.000/83.3 %), IoU upper trunk .87 -> .85,
    # upper arms .73/.55 -> .67/.63; seed 23 row unchanged (91.7/91.7/0.846/100 %), IoU upper
    # trunk .89 -> .88, lower .91 -> .90, upper arms .62/.60 -> .65/.60.
    # 0 trims at the arm threshold (session 4's behaviour).
    front_fit_trim_m: float = 0.015
    # ... and points further behind the current surface than the arm threshold (front_min_m +
    # front_noise_sigmas sigma(z): what an arm lying on the chest stands in front of it, mirrored)
    # are not the trunk's front surface either: a hand or forearm behind the back showing beside
    # the waist, the far arm past a turned chest. Left in, the least-squares surface bent back
    # towards them and the chest in front of the bend went to the upper arms: tests/perception/
    # test_segmentation.py's hand_on_head_other_behind at 1.5 m with the foreground's limb pieces
    # (ForegroundConfig.limb_piece_min_area_m2) keeping the hand behind the back (a 174 px piece
    # 0.30 m behind the chest, in the upper-trunk band): 3183 chest pixels labelled left upper
    # arm, upper-trunk IoU 0.91 -> 0.70; with this trim 0.91. False = one-sided (session 6).
    front_fit_trim_behind: bool = True
    # Hysteresis of the arm test: a trunk point in front of the surface by more than the
    # refits' trim (front_grow_m + 1 sigma(z), as front_fit_trim_m) that is 8-connected
    # through such points to a patch past the arm threshold is the same arm's surface, not chest. An upper arm drawn in over the chest
    # (crossed, grasping an elbow) stands only ~its radius in front where it meets the chest's
    # side, so the arm threshold alone cut it in two at the chest: tuning seed 7 crossed_front
    # (hold 9, 1.5 m) GT right-upper-arm pixels left in the upper trunk lay 2.3-5.1 cm (10th-90th
    # percentile) in front of the chest's own surface against a 4.1 cm threshold, and the arm
    # came in one piece (over min_part_area_m2) or two (each under it) frame to frame. The
    # growth reaches only a wrist breadth (2 x front_seed_ratio H) beyond the points past the
    # arm threshold: it bridges a cut through the arm, it does not spread over the chest's
    # own forward-bulging parts (10-20 % of a chest's points lie more than 1.5 cm + sigma in
    # front of its quadratic on tuning seed 7). 0 = off.
    # OFF by default (0.015 is the value measured): on, replay of tuning seed 7's cached held
    # frames finds crossed_front hold 9 (right upper arm 0 flips, was 84; box max dev 2.3 %;
    # GT right-upper-arm pixels labelled it 32 -> 87 %, on grasp_other_elbow hold 5 52 -> 79 %),
    # but evaluate --quick loses hands_behind_leaning_forward: seed 23 hold 7 (1.2 m) not found
    # (100 -> 91.7 %), seed 7 hold 11 (1.5 m) upper trunk yaw 25 deg for -9 (level 100 -> 90 %):
    # the chest leaning toward the camera is grown into. Restricting the seeds to patches no
    # broader than an arm did not change that; the cause is not yet found.
    # Session 7, with front_fit_trim_behind and the limb pieces on: that loss is gone --
    # evaluate --quick with 0.015, seed 23 91.7/91.7/0.846/100 % and seed 7 100/100/1.000/91.7 %
    # (both as with 0), 0 phantoms, hands_behind_leaning_forward found and read right on both
    # (likely the hands behind the back the surface fit had bent back to); IoU upper arms
    # .652/.603 -> .641/.663 (seed 23), .717/.640 -> .685/.680 (seed 7), upper trunk -.01. But
    # the gain is smaller than measured in session 6 (per-hold replay, /tmp/hand7/jit.py):
    # seed 7 hold 9 right upper arm absent on 98 -> 81 of 165 frames (still flickering), hold 5
    # on 164 -> 0 (IoU 0 -> .53; that hold is broken by its right lower arm, 37 frames off). Still
    # off: no larger tuning set (--poses 30) was run with it, and its cost is unmeasured.
    front_grow_m: float = 0.0
    # The growth starts only from a patch of points past the arm threshold at least this
    # share of stature across (half the wrist breadth, 0.5 x 0.032 H, Drillis & Contini 1966,
    # projected at the trunk's depth: the narrowest limb lying in front is that broad): a
    # forearm's 1-3 px edge of mixed readings or noise specks start none. Without it (tuning
    # seed 7 hands_clasped_front, hold 2), such edges grew into the speckled chest below the
    # clasped forearms.
    front_seed_ratio: float = 0.016
    # What remains beside the trunks (the upper arms' candidates): its strips thinner than
    # arm_open_px (what a square opening that wide removes) are not labelled as the part they
    # join but left to the gap filling below (fill_gap_px): a strip 1-3 px wide is where the
    # trunk's lateral cut falls on the chest's flank (its midline and half-width move a pixel or
    # two frame to frame), not an arm. Joined 8-connected to the arm above the shoulder, that
    # column carried the upper arm's box down the chest on alternate frames: tuning seed 23
    # hold 8 (hand_on_head_other_behind, 2.6 m), right upper arm box bottom row 348 <-> 308,
    # 8.3 % of the image; the column's rows below the shoulder (28 of 31 frames sampled) were
    # 1 / 2 / 3 px wide on 265 / 480 / 72 rows, so 4 (at 3 a 3 px stretch of it was kept and
    # the box still ran to rows 319-325). The parts, their areas (min_part_area_m2) and sides are still decided
    # on the whole of what remains: removed before them, the opening cut an upper arm going
    # behind the back (tuning seed 7 hold 11, 1.5 m, 2193 px against a 1913 px floor) at its
    # 3-4 px neck, and it fell under the floor on some frames. As lower_body_open_px for the
    # legs, in pixels: the strip's width comes from the cut, not from the body's size (at half
    # the wrist breadth projected, 8 px at 1.8 m, it removed a whole upper arm behind the back
    # seen edge-on: tuning seed 23 hold 2, IoU 0.70 -> 0.01). 0 or 1 = off (session 6).
    arm_open_px: int = 4
    # Remaining fragments smaller than this (m^2) are not upper arms: half of an upper arm seen
    # from the front (0.30 x 0.08 m). A 0.005 m^2 bound sat right where the slivers of a hidden
    # upper arm beside the trunk measure, so they flickered in and out frame to frame and broke
    # static poses (scripts/diagnose_holds.py); a visible upper arm is far above this one.
    min_part_area_m2: float = 0.012
    # A remaining piece under that area still is an upper arm's when a forearm lying across
    # the arm cut it off (trunks._join_occluded_pieces): it is on that arm's side of the
    # midline, touches a lower arm, and lies within a forearm's breadth of the arm (0.032 H,
    # Drillis & Contini 1966 wrist/forearm breadth, projected at the person's depth) -- the
    # width of what hides the arm between the two. Tuning seed 7 crossed_front (hold 9, 1.5 m):
    # the right upper arm's elbow end below the crossed forearm (31 % of its GT pixels, under
    # min_part_area_m2 alone) was joined to it or dropped as the cut moved, and its box
    # jumped 12 % frame to frame. A piece must be at least a forearm's breadth square (the
    # same breadth, squared): 1-40 px specks beside clasped hands (seed 7 hold 2) joined and
    # moved the arm's box 2-4 %. 0 = off.
    occluded_join_ratio: float = 0.032
    # Unlabelled foreground pixels (depth holes, slivers) within this many pixels of a part
    # take its label (Kinect v1 random holes are a few pixels across).
    fill_gap_px: int = 2
    # The lower body is the legs' connected data below the hips after an opening of this many
    # pixels: the 1-3 px non-skin rims of hands hanging below the hips, and specks, are not
    # legs -- included, they made the box's width jump by several % between frames and broke
    # every static pose (II-E). Fragments under lower_body_min_fraction of the largest go too.
    lower_body_open_px: int = 5
    lower_body_min_fraction: float = 0.2
    downsample: int = 1
    # Each lower arm's side from what it joins (arm_sides.py, after step 6): its outline's
    # contact with each upper arm (upper arms come from the trunk's sides) where the two are
    # one surface (the foreground's Kinect v1 edge rule). A contact is an upper-arm pixel within
    # side_reach_m of the lower arm (the gap filling's reach, 2 px, at ~3 m: 0.01 m); the
    # skin-only answer is exchanged only when the exchanged pairing's contact is
    # side_margin_ratio x the current one's and longer by side_min_contact_m (a forearm's
    # half breadth, 0.5 x 0.032 H ~ 0.03 m, Drillis & Contini wrist/forearm breadth) -- a tie
    # (forearms stacked across the body, each hand at the other elbow) keeps it.
    arm_sides: bool = True
    side_reach_m: float = 0.01
    side_margin_ratio: float = 2.0
    side_min_contact_m: float = 0.03


@dataclass(frozen=True)
class FragmentConfig:
    """Re-joining a lower arm's pieces before Table I (ours; the paper is silent).

    A hanging hand meets the forearm at the wrist, the narrowest point of the arm (wrist
    breadth ~0.034 H vs. hand breadth 0.058 H, Drillis & Contini 1966); shading, a watch strap
    or a bracelet there leaves a skin map whose wrist comes and goes from frame to frame, and
    the hand then flickers between part of the lower arm and a separate (noise) region: the
    lower arm's box jumps by the hand's length (~7 % of the image height at 2 m) and no held
    pose survives 4 s. A piece smaller than any head that lies within ``gap_m`` of the end of
    an elongated skin region, along its major axis and at its depth, is the same limb.
    """

    enabled: bool = True
    # A watch strap or wrist shadow: non-skin across the wrist up to a strap's width (men's watch
    # straps 18-22 mm) -- also what the skin map's 3 x 3 opening leaves of a wrist whose
    # foreground is a 1-2 px line (its other readings lost, seen edge-on): tuning seed 7 / 11
    # at 2.5-3.0 m, 4-5 rows = 1.7-1.9 cm, which 0.015 (session 4) leaves separate noise regions
    # on single frames (the lower arm's box then jumps 5-6 % of the image). 0.022 with
    # missing_gap_m 0.03 and at_end_depth: see the note below the fields.
    gap_m: float = 0.022
    # hand and forearm at one depth (a hand 10 cm in front is not its wrist): the piece's median
    # reading vs, with at_end_depth, that of the region's end it continues (the last quarter of
    # its length), else the whole region's median (session 4), which a forearm slanting towards
    # the camera moves away from its wrist (tuning seed 7 at 3.1 m: forearm median 3.08 m, its
    # wrist end and the hand 2.97-3.03 m)
    max_depth_step_m: float = 0.10
    at_end_depth: bool = True
    max_axis_angle_deg: float = 35.0  # the hand continues the forearm's axis (wrist flexion aside)
    min_eccentricity: float = 0.8  # the region it joins is elongated (a forearm, not a face)
    # ... and the gap may also hold pixels with no depth reading (not in the foreground, so never
    # skin-tested), up to missing_gap_m more: a Kinect v1 loses the readings of a wrist seen
    # edge-on (the hand's root, narrower than the hand and the forearm: wrist breadth 0.034 H vs
    # hand breadth 0.058 H, Drillis & Contini 1966) over a few rows (tuning seed 7's start pose
    # at 3.2 m: 3 rows, 1.8 cm, so the hand stayed a separate noise region on 10-25 of 55
    # frames and the lower arm's box jumped 5 % of the image). 0.03 m: 0.017 H at H = 1.75 m,
    # half the wrist's breadth -- a gap the wrist could hide, not a second limb's distance.
    missing_gap_m: float = 0.03
    # These three are on (session 7) with ForegroundConfig.limb_piece_min_area_m2, which keeps the
    # hand in the foreground for them to join. Each measured with the pieces on (per-hold replay,
    # lower-arm frames off the median box by > 2.5 %, left / right): tuning seed 7 hold 23 (at
    # sides, 3.2 m) pieces alone 14 / 21 of 165, + gap_m 3 / 5, + missing_gap_m 2 / 5, +
    # at_end_depth alone 14 / 21, gap_m + missing_gap_m 2 / 4, all three 1 / 0; seed 11 hold 24 (2.6 m) 5 / 3 -> 2 / 0
    # (at_end_depth alone 5 / 3); reach_toward_robot (seed 7 holds 21, 35, 2.4 m) within 2.5 % on
    # every frame with any of them.


@dataclass(frozen=True)
class SegmentationConfig:
    """All of segmentation steps 1-6. Load overrides with SegmentationConfig.from_toml(path)."""

    foreground: ForegroundConfig = field(default_factory=ForegroundConfig)
    floor: FloorConfig = field(default_factory=FloorConfig)
    initialisation: InitialisationConfig = field(default_factory=InitialisationConfig)
    skin: SkinConfig = field(default_factory=SkinConfig)
    table_i: TableIConfig = field(default_factory=TableIConfig)
    separation: SeparationConfig = field(default_factory=SeparationConfig)
    trunks: TrunkConfig = field(default_factory=TrunkConfig)
    fragments: FragmentConfig = field(default_factory=FragmentConfig)

    @classmethod
    def from_dict(cls, data: dict, *, origin: str = "segmentation config") -> "SegmentationConfig":
        """Sections [foreground], [floor], ... each overriding some fields; unknown names are errors."""
        if not isinstance(data, dict):
            raise InputError(f"{origin}: expected a table of sections")
        sections = {f.name: f for f in fields(cls)}
        kwargs = {}
        for name, values in data.items():
            if name not in sections:
                raise InputError(f"{origin}: unknown section [{name}]; expected one of {', '.join(sections)}")
            if not isinstance(values, dict):
                raise InputError(f"{origin}: [{name}] must be a table of fields")
            default = getattr(cls(), name)
            known = {f.name: f for f in fields(default)}
            for key, value in values.items():
                if key not in known:
                    raise InputError(f"{origin}: [{name}] unknown field {key!r}")
                expected = type(getattr(default, key))
                if expected is float and isinstance(value, int) and not isinstance(value, bool):
                    value = float(value)
                if not isinstance(value, expected) or isinstance(value, bool) != (expected is bool):
                    raise InputError(f"{origin}: [{name}] {key} must be {expected.__name__}, got {value!r}")
            kwargs[name] = replace(default, **values)
        return cls(**kwargs)

    @classmethod
    def from_toml(cls, path: str | Path) -> "SegmentationConfig":
        data = read_toml_config(path, "segmentation config")
        if "segmentation" in data and isinstance(data["segmentation"], dict):
            data = data["segmentation"]
        return cls.from_dict(data, origin=str(path))

    def to_dict(self) -> dict:
        return {f.name: {g.name: getattr(getattr(self, f.name), g.name)
                         for g in fields(getattr(self, f.name))}
                for f in fields(self) if is_dataclass(getattr(self, f.name))}


DEFAULT_SEGMENTATION_CONFIG = SegmentationConfig()
