"""Thresholds of segmentation step 1: the depth-based person extraction and the floor plane (paper II-C), with their derivations."""

from __future__ import annotations

from dataclasses import dataclass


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
    # ... and only within a person's size: the seed's box and the piece's together at most
    # person_max_width_m wide and person_max_height_m tall (below), the person test's own
    # bounds. A desk or table beside the person (smaller than a wall, at the person's depth)
    # touched by their hand was attached, and the person's box ran on to the image's border
    # (tuning seed 11 hold 10, reach at 3.4 m: a desk with its monitor, 0.30 m^2, on alternate
    # frames; the box 1.9 m wide, the tracker then took it for something else 0.8 m away).
    attach_within_person_size: bool = True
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
    # ... and farther out, where the coarse grid's edge test leaves less than that of a hand
    # seen edge-on: it removes the cell on each depth-edge side, ds z / f (12 mm at 3.5 m), of a
    # hand limb_piece_hand_thickness_m thick (ANSUR II hand thickness at the metacarpals ~0.03 m)
    # and limb_piece_hand_length_m long (0.108 H at H = 1.75 m, Drillis & Contini 1966), so the
    # strip left is L (t - 2 ds z / f) (0.0027 m^2 at 2.3 m: the 34-43-cell pieces measured
    # above; 0.0011 m^2 at 3.5 m, under a cell wide, which the depth noise breaks into pieces
    # of 3-9 cells: tuning seed 11 hold 14, at sides at 3.5 m, where the pieces under 0.0014 m^2
    # were dropped and the lower arms' boxes jumped 5-6 % of the image). A piece needs
    # limb_piece_strip_fraction of that strip (the same half as above) when that is less than
    # limb_piece_min_area_m2, and never fewer than limb_piece_min_cells grid cells (one cell
    # and its two neighbours: a lone cell or a pair is the noise's). Earlier a literal 8 cells.
    limb_piece_hand_thickness_m: float = 0.03
    limb_piece_hand_length_m: float = 0.19
    limb_piece_strip_fraction: float = 0.5
    limb_piece_min_cells: int = 3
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
    # A person cut into pieces by a depth edge (hands clasped or forearms across the waist: an
    # upper body and two legs, none person-sized alone) is found by the union of the pieces
    # when nobody passed alone; with this on, also when the union is NEARER than a component
    # that passed (the paper's person is the nearest; tuning seed 5 holds 9 and 10, a cabinet
    # 1.5 m behind the person taken instead). Such a union must also have a head on its top
    # (head_top_m above, not cut by the image's top) and lie clear of the image's side borders
    # by border_margin_px: furniture nearer than the person and cut by the image's border,
    # unioned with a neighbour, passed the other tests (session 8's revert of this union).
    split_person_before_candidate: bool = True
    # The union is seeded from pieces of at least union_seed_min_area_m2 (about a face seen from
    # the front, 0.15 x 0.20 m; smaller pieces are limbs' ends, which _attached joins to a seed),
    # nearest first, at most union_max_seeds per frame (a cost bound: each try is a union and a
    # person test).
    union_seed_min_area_m2: float = 0.03
    union_max_seeds: int = 6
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
    # Far-wall removal (FloorPlane.far_wall): a reading less than far_wall_sigmas x the axial
    # noise plus one disparity step in front of the wall (or behind it) is the wall's: 2.5 sigma
    # holds ~99 % of the noise, the step the quantisation (a reading is up to half a step off,
    # the plane's offset fitted on such readings as much again): 0.086 m at 3.55 m. A person
    # 0.3 m in front of the wall joined it through their flank at both edge thresholds and was
    # never found (tuning seed 12 --poses 30 hold 17, reach at 3.4 m: person 3.27 m, wall
    # 3.55 m); their front stays (a back or an arm touching the wall loses only what lies
    # within the margin of it). Only on a frame where nobody is found with the wall (a last
    # try after edge_retry_sigmas, extract_foreground): removed on every frame, it cut loose
    # furniture in front of the wall that then passed the person tests beside the person
    # (held-out seed 9001: "2 people in range" on every frame, 0 of 36 holds found). 0: never.
    far_wall_sigmas: float = 2.5
    # Background model (optional): a pixel is background when it is no more than
    # background_tol_m in front of the recorded empty-scene depth.
    background_tol_m: float = 0.10
    # Components are labelled on a grid downsampled by this factor (exactness not needed to
    # find people; the mask is then refined at full resolution by depth agreement).
    # 3 saves ~1.1 ms a frame (paired bench_ab, 120 frames) but costs accuracy whatever the
    # person search's cell thresholds (session 10, evaluate --quick, snapshots of f2404cf):
    # seed 7 loses hold 2 (hands clasped at 1.6 m: lower-trunk yaw 12 for 30 deg, level
    # 100 -> 90.9 %) and lower-arm IoU .744/.776 -> .718/.744; seed 23 keeps its row but lower
    # arms .678/.741 -> .648/.727, head .936 -> .923. The grid's 3 px cell is a third of an
    # edge-on forearm at 2-3 m, and the edge test's cut cells leave less than a cell of a hand
    # at >= 2.9 m (test_foreground_limb_pieces*). Cutting only an edge's far side on the grid
    # (foreground_growth.near_side_free) keeps those hands but not seed 7 (same hold lost).
    downsample: int = 2
    # The person's depth (Foreground.person_depth_m) is the median of the silhouette's readings
    # on every depth_median_step-th row and column: at step 2 a person at 3.5 m still gives
    # ~3000 readings, whose median lies within ~1.25 x 0.15 m / sqrt(3000) ~ 3 mm (the trunk's
    # spread of depths ~0.15 m; a median's standard error) of the full one: 0.1 % of the depth,
    # for every pixel threshold projected at it. 1: every reading (sessions 1-7).
    depth_median_step: int = 2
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
    # Carrying the plane across frames (floor_plane.track_floor): the robot's Kinect is fixed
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
    # ... and that plane, when it bounds the room (no more than max_below_fraction of the
    # readings more than below_margin_m behind it, as the floor has nothing below it; a cabinet
    # front has the wall behind it), is kept with the floor as its far wall (FloorPlane.far_wall),
    # whose readings the foreground removes (ForegroundConfig.far_wall_sigmas).
    far_wall: bool = True
    wall_grid_step_px: int = 8
    wall_iterations: int = 120
    wall_neighbourhood_px: int = 48
    wall_min_fraction: float = 0.12
    wall_max_depth_m: float = 3.8
    wall_min_width_m: float = 1.0
    wall_min_height_m: float = 0.8
