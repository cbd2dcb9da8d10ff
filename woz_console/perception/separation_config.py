"""Thresholds of segmentation step 5: separating touching skin regions, Cases 3a, 3b and 4 (paper II-D-1), with their derivations."""

from __future__ import annotations

import math
from dataclasses import dataclass

from woz_console.perception import anthropometry as anth

_H, _A = anth.HEAD_SKIN_BREADTH_M, anth.HEAD_SKIN_LENGTH_M
_LAB = anth.LOWER_ARM_SKIN_BREADTH_M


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
    # Case 3a refined (forearm_strips.split_crossed, ours): each forearm is a straight strip of
    # 2 x crossed_strip_half_width_m, the mid forearm breadth (0.07-0.08 m, anthropometry
    # LOWER_ARM_SKIN_BREADTH_M); strip directions searched every crossed_angle_step_deg (PCA
    # refines the line after). A remainder below crossed_min_rest_fraction of the region is
    # not a second forearm (then the paper's major-axis cut is kept).
    crossed_strip_half_width_m: float = 0.04
    crossed_angle_step_deg: float = 3.0
    crossed_min_rest_fraction: float = 0.2
    crossed_refine_iterations: int = 6  # two-line k-means steps after the strip fit
    # Before the strips: where one forearm lies in front of the other the region holds a depth
    # step of a forearm's thickness (LOWER_ARM_SKIN_BREADTH_M >= 0.045 m) all along the front
    # one's outline, against at most the Kinect v1 surface-continuity threshold between
    # neighbours on one surface (kinect_noise.kinect_edge_threshold_m: the foreground's edge
    # rule); cut there, the nearest piece is one forearm and the pieces behind it the other
    # (forearm_strips.split_by_depth; ours). The strips cut stacked near-parallel forearms
    # (a hand grasping the other elbow) along the region's length, each "forearm" then half of
    # both. OFF (measured, session 10): in the synthetic sets the two forearms' depths where
    # they meet differ by 0-1.8 cm (every crossed / grasp hold of tuning seeds 3, 5, 7, 11, 12,
    # 23; the renderer lets the arms interpenetrate), under the 4 cm continuity threshold, so it
    # never cut (0 of seed 3's 430 cached held frames, 0 of 80 crossed / grasp / clasped frames
    # of seeds 3 and 5). A pending fix for real recordings,
    # where the front forearm lies a forearm's thickness nearer: turn on and measure there.
    crossed_depth_split: bool = False
    # Each forearm's extent along its axis is measured on the points nearer its axis than the
    # other's by crossed_extent_margin half-breadths (forearm_strips.split_crossed): stacked
    # forearms' axes lie about one forearm breadth apart, so the points of one forearm's end
    # beyond the other's straddle the midway line and stretched both segments over the
    # region's whole length (tuning seed 5 hold 10). 0 = the nearer axis alone.
    crossed_extent_margin: float = 1.0
    # A third start for the two-line fit: the lines through the region's two end thirds along
    # its major axis, each forearm's hand end (forearm_strips.split_crossed). A fit whose two
    # forearms hold about as much of each of the region's ends (the outer crossed_end_fraction
    # of its pixels) -- |share of one end - share of the other| held by the first forearm below
    # crossed_end_exclusive_min -- is the two parallel diagonals of forearms stacked across the
    # body (each hand reaches past the other's elbow, so each forearm holds one end): the best
    # fit holding them apart is taken instead; so is the end-thirds fit for a region split by
    # the major axis (one strip nearly covering it). Measured (separate_regions replayed on
    # every 5th held frame of quick tuning seeds 3, 5, 7, 11, 12, 23): diagonal fits hold the
    # ends 0.01-0.16 apart, fits along the forearms 0.4-1.0 (0.47-0.52 for seed 12 hold 8's
    # stacked grasp, kept); 0.3 between. 0 = off.
    crossed_end_exclusive_min: float = 0.3
    # Left/right of the two crossed forearms: who holds the region's extreme ends, the outer
    # crossed_end_fraction of its pixels on each side (lower_arm_sides._end_reach; the ends are the
    # hands, ~0.1-0.2 m of a 0.5-0.8 m wide region of two forearms).
    crossed_end_fraction: float = 0.1
    # Upper-arm skin below a short sleeve joined to the forearm (elbow_trim.trim_upper_arm_skin,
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
    # than every piece by away_head_margin in region_shapes._headness (1 = a quarter metre nearer
    # the expected head, more than any shape difference): the head is that one. A Case 1 region
    # too big for a head that is away so is two lower arms touching too (tuning seed 11 hold 3,
    # hands clasped at 2.2 m: the V of both forearms passes eqs. (1)-(3), and its best neck went
    # from an elbow's sleeve edge to the hands' meeting between frames). 0 = the distance alone.
    away_head_margin: float = 1.0
    # Two lower arms touching away from the head are split as two straight forearm strips
    # (forearm_strips.split_crossed, Case 3a's refined method), not at the most even neck: clasped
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
    # ... and so does one whose lower-arm piece is two straight forearm strips (_two_strips):
    # the second strip, in what the first leaves, is longer than any hand (HAND_LENGTH_RATIO
    # 0.108 H at STATURE_MAX_M 2.10 m = 0.227 m: a hand bent at the wrist is not a second
    # forearm) and so than any upper-arm skin piece the elbow trim cuts (upper_arm_skin_max_m /
    # 0.9 = 0.18 m). A face, a hand at the chin and the other forearm across under its elbow
    # (tuning seed 23 hold 11, 2.0 m) passed the area bounds as one 3b region: its arm piece
    # measured second strips of 0.26 m, single forearms with a hand or upper-arm skin 0.12-0.16
    # m (seeds 7, 23). 0 = off.
    case_4_second_strip_min_m: float = round(anth.HAND_LENGTH_RATIO * anth.STATURE_MAX_M, 3)
    # Left/right of two lower arms when exactly one reaches the head (within hand_at_head_gap_m
    # of the head's pixels): its elbow is its end away from the head, on its own side; the
    # other forearm takes the other side (ours; separation.separate_regions). The gap is a
    # hand's breadth (_LAB.high, 0.10 m): a hand raised to the chin or cheek is often a skin
    # region of its own, a shadowed or noisy strip apart from the face (tuning seed 17 hold 2,
    # hand to chin on the other arm at 3.5 m: the session-6 gap, 0.02 m for the cut between
    # them, missed it and both forearms' "more lateral end" met under the raised elbow, sides
    # swapped on 28 of 30 held frames; lower-arm IoU .06 -> .69; seeds 3 and 7 .54 -> .57,
    # .53 -> .56; 0.06 m fixed seed 17 only).
    hand_at_head_sides: bool = True
    hand_at_head_gap_m: float = _LAB.high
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
    # A lower arm whose ends' 3D line leaves the image plane by more than reach_elbow_min_deg
    # and whose nearer end lies at least reach_hand_front_min_m in front of the person's depth
    # points at the camera (a reach towards the robot): its elbow is its farther end, not its
    # more lateral one (lower_arm_sides.reaching_elbow_end; ours). The hand is then farther in
    # front of the body than the smallest person's forearm (FOREARM_LENGTH_RATIO 0.146 H at
    # STATURE_MIN_M 1.40 m = 0.20 m) could bring a hand resting on it. Measured (tuning seeds 3,
    # 5, 7, 23 every 10th held frame, seed 17 holds 8/23/29; person depth - nearer end, angle):
    # the seven reach holds 0.41-0.57 m, 48-73 deg; the steep forearms that are not reaching --
    # hand on head 0.04 / 0.10 m, 46 / 51 deg (there the farther end is the hand), hands on hips
    # -0.06 m, 46 deg. Each end's depth is the median over the region's pixels within
    # reach_end_radius_m of it (a hand's breadth / 3). 0 = off.
    reach_elbow_min_deg: float = 45.0
    reach_hand_front_min_m: float = round(anth.FOREARM_LENGTH_RATIO * anth.STATURE_MIN_M, 3)
    reach_end_radius_m: float = 0.03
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
    # The converse (ours): a region Table I calls Case 3b that fits within that rectangle and
    # covers the head position (region_shapes._contains, 0.06 m) while no region is Case 1 is the
    # head. Table I reaches 3b there only by its fall-through (N just over eq. (1)'s N_Hmax,
    # below eq. (10)'s N_CAmax): a face on a long neck, the head bowed forward, measures
    # 1.00-1.02 x N_Hmax and alternated Case 1 / 3b frame to frame; cut at the chin, the neck
    # or the face was then a "lower arm" (tuning seeds 11 and 12 hold 7, hands behind the back
    # leaning forward at 1.9 / 2.8 m: arms read N,N for A,A). A region that large is a large
    # face (N_Hmax is the largest face's ellipse, 0.17 x 0.34 m); a hand touching it adds its
    # breadth (LOWER_ARM_SKIN_BREADTH_M, >= 0.045 m) beside or its length (HAND_LENGTH_RATIO
    # 0.108 H >= 0.15 m) below, and with the forearm past that rectangle. False = off.
    head_sized_3b_is_head: bool = True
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
    # ... and so is a Case 1 region larger than a head (a hand on the head or at the temple,
    # the forearm beside the face): the face traced by rows, the rest one lower arm (ours).
    # Cut at its best Delaunay neck, the cut moved between the wrist and across the face frame
    # to frame (tuning seed 5 hold 29, hand on head at 2.4 m: on 2 of 6 held frames the lower
    # arm was the forehead + forearm, the head the chin below it; that arm read N for T).
    head_rows_case_1: bool = True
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
