"""Thresholds of segmentation step 6: trunks, upper arms and lower body (paper II-D-2), with their derivations."""

from __future__ import annotations

from dataclasses import dataclass

from woz_console.perception import anthropometry as anth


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
    # the gain is smaller than measured in session 6 (per-hold replay):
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
    # The upper arm's corridor: an upper arm drawn in over the chest (crossed, grasping the other
    # elbow, a hand at the chin on the other arm) runs from its shoulder to its lower arm's elbow
    # end, and where it meets the chest's side it stands only 1.5-4.4 cm in front of the chest's
    # own surface (tuning seeds 3 and 23, those poses: GT upper-arm pixels left in the upper
    # trunk, median 2.6-4.4 cm in front of a surface fitted to the GT chest), under the arm
    # threshold above -- but also where 18-31 % of the chest's own points lie beyond 1.5 cm
    # (the outer 30 % of its breadth), so no threshold alone separates them, and at this
    # renderer's and a Kinect v1's disparity quantisation (1.2 cm at 1.9 m, 3.2 cm at 3.1 m)
    # the arm's edge is no measurable depth step. Inside the corridor -- within
    # arm_corridor_half_width_ratio x H of the segment from the shoulder (the midline at the
    # neck +- half the biacromial breadth 0.259 H, at the shoulders' height) to the elbow end of
    # that side's lower arm (its more lateral end; an end on the other side of the midline or
    # farther than a stretched upper arm 1.25 x 0.186 H is no elbow: no corridor) -- a point in
    # front by more than the trunk's own scatter (arm_corridor_grow_m + sigma(z), as
    # front_fit_trim_m) that joins, through such points in the corridor, a limb-wide patch
    # (front_seed_ratio) past the arm threshold is that arm's surface. Half width: the upper
    # arm's radius 0.027 H (ANSUR II biceps circumference / 2 pi, Gordon et al. 2014) plus where
    # its axis ends are placed: the biacromial point is not the arm's axis (a radius lateral to
    # it) and an end's 5 % mean sits inside the hand/elbow (~ a forearm breadth 0.032 H in), so
    # 0.027 + 0.027 + ~0.016 = 0.07 H. Tuning seeds 3, 5, 12, 23 (cached held frames,
    # 120, re-segmented): one arm diameter 0.054 H
    # raised upper-trunk IoU on the arms-in-front poses .738 -> .749 but read 2 frames' yaw class
    # wrong more; 0.07 H .752, 2 more right; checked on seeds 17, 11 (60 frames): .810 -> .824,
    # 1 more right. evaluate --quick with 0.07 (paper rows, each against the same tree with 0):
    # seed 12 83.3/75.0/0.696/100 % -> 91.7/83.3/0.836/100 % (hold 10, crossed_front at 2.1 m:
    # upper-trunk yaw -21.6 deg, A, for -8.4 -> N); seeds 7 (100/100/1.000/91.7 %), 23
    # (91.7/91.7/0.846/100 %), 3 (91.7/91.7/0.818/100 %) and 5 (60.0/60.0/0.344/83.3 %)
    # unchanged, 0 phantoms; right upper-arm IoU .62 -> .67 (seed 7), .61 -> .67 (23), other
    # IoUs within .01-.02.
    # OFF by default (0.07 is the value measured): it costs segment_trunks +0.8-1.0 ms CPU per
    # frame on the bench frames (per stage, interleaved with a HEAD snapshot,
    # loaded 2-core machine), against a 0.3 ms budget -- mostly per-call numpy overhead of the
    # lower arms' ends and the corridor growth, which run on 253 of the 269 bench frames (a
    # limb-wide patch past the arm threshold is in front on nearly all of them) -- and the gain
    # in yaw is small: it removes the arm's lower part, not its upper part near the shoulder,
    # which lies at the chest's own depth (seed 23 hold 4: +13.5 -> +10.5 deg, oracle 0).
    # 0 = off.
    arm_corridor_half_width_ratio: float = 0.0
    # An arm's occluding edge (trunk_occlusion.py): going outward from the midline along a row,
    # an upper-trunk candidate beyond a step TOWARDS the camera of more than occluding_step_min_m
    # + occluding_step_levels Kinect v1 disparity steps (kinect_noise: z^2 / (8 f b), 2.87e-3 z^2 m) between pixels
    # occluding_step_gap_px apart, and before a step back, is not chest but what lies over it
    # (an upper arm hanging beside a turned chest or drawn in across it). A convex chest
    # only recedes outward, or approaches smoothly when turned (< 0.5 cm per 2 px at 30 deg
    # and 2 m); the arm's outline stands up to its radius (0.027 H ~ 4.6 cm) off the surface
    # behind it. Mechanism (tuning seeds 3, 5, 12, 23, utgap's held frames): a hanging or
    # drawn-in upper arm inside the chest's half-width at the chest's own depth (seed 3 hold 8,
    # crossed_front 1.7 m, turned: 1324 GT left-upper-arm px labelled upper trunk, yaw -25 deg
    # for -5 with GT labels) shows a 3-6 cm step at its inner outline, none along the chest;
    # the trunk's midline itself is not the cause (neck -> lower-trunk line within 0.7 / 0.9 cm
    # median, 1.6 / 2.2 cm p90, of the true axis at the shoulders / waist on the arms-in-front
    # frames). Measured with 0.01 (replayed frames, 150, seeds 3, 5, 12, 23,
    # 11): see the commit message; evaluate --quick paper rows unchanged on seeds 7, 23, 12, 3, 5,
    # 11 (seed 12 hold 10 crossed_front yaw -21.6 -> -17.0 for -8.4, still A), 0 phantoms; but
    # evaluate --poses 30 --seed 17 worse: 90.3/83.9/0.851/86.1 % -> 83.9/77.4/0.754/86.1 %
    # (upper-trunk agreement 87 -> 94 %, lower trunk 90 -> 87 %, lean 100 -> 97 %; hold 9
    # grasp_other_elbow 3.2 m lower-trunk yaw 3.8 for -0.6; hold 27 found with a wrong level,
    # hold 34 crossed_front 2.6 m lost), 0 phantoms.
    # OFF by default (0.01 is the value measured): it costs segment_trunks +0.5-0.8 ms per frame
    # (per stage, interleaved with a HEAD snapshot, loaded 2-core machine; budget
    # 0.3): the bench frames' arms at the sides make ~450 steps a frame inside the chest's band.
    # 0 = off.
    occluding_step_min_m: float = 0.0
    # An upper arm drawn in over the chest's flank (grasping the other elbow, crossed, a hand at
    # the chin) lies inside the chest's half-width (measured in the start pose, arms hanging
    # beside it) at the chest's own depth: tuning seeds 3, 23, 12, 5 (held frames), GT visible
    # chest half-width 0.087-0.128 m on those poses against a band of 0.127-0.184 m; 1100-1300
    # GT upper-arm px a frame labelled upper trunk on crossed / grasp. What of the arm lies
    # outside the band still shows where it ends: along a row, the run of body pixels (and
    # sensor holes) beyond the band's outermost candidate is the arm's visible part, and an
    # upper arm is arm_strip_breadth_ratio x H across (its diameter 2 x 0.027 H: ANSUR II biceps
    # circumference / pi, Gordon et al. 2014; GT arm runs beside the chest measured 0.045-0.058 H,
    # median per hold, seeds 3 and 23), so the band's candidates within that breadth of the run's
    # outer end are the arm's (trunk_occlusion.arm_strip). Not when the run is shorter than
    # arm_strip_min_out_px or arm_strip_min_out_share of the breadth (a flank spilling past the
    # half-width, an arm's rounded end), nor when it is short of the breadth by less than
    # arm_strip_min_take_share of it (an arm a little thinner than the mean hanging beside the
    # chest: 0 took 1-3 px of chest a row there; lower-trunk class 642 -> 643 of the 715
    # frames below with 0.25), nor when it lies more than arm_strip_behind_m behind those candidates on
    # average (an arm behind the back or the far flank shows a sliver: the chest beside it is
    # chest; 0.05 cut 2382 chest px beside hands behind the back, seed 23 hold 7; 0 missed the
    # crossed arms: crossed_front 14 of 36 frames right as without the strip, 0.02 27).
    # Measured on held frames (upper-trunk yaw class right / lower trunk / lean / UT IoU / GT
    # upper-arm px in UT per frame), all 715 of seeds 3, 23, 12, 5 (tuned on) and 7, 11, 17:
    # 613 -> 628 / 643 -> 643 / 699 -> 687 / .859 -> .870 / 294 -> 138 (crossed_front 36 -> 52
    # of 72); the lean losses are upright -> forward (hand_to_chin, hands_clasped: the lean
    # reads ~1-4 deg more forward once the arm's strip is out of the chest; level-neutral).
    # Breadth 0.035 / 0.045 H (seeds 3, 23, 12, 5, without the take share): UT 300 / 305 of 360
    # (0.054: 309; none: 297). evaluate (paper rows, against HEAD 9799576):
    # --quick --seed 12 91.7/91.7/0.850/100 % -> 100/100/1.000/100 % (hold 10, crossed_front at
    # 2.1 m: upper-trunk yaw -21 -> -8 deg, N as true); seeds 3, 5, 7, 23, 11 rows unchanged
    # (without the take share; seed 3 kappa .818 -> .821); --poses 30 --seed 17 93.9/87.9/0.907/
    # 91.7 % -> 88.2/82.4/0.822/94.4 %: hold 27 (hand_to_chin, 1.1 m) found, read with lean upright
    # for left (the pipeline reads it upright without the strip too, frame level), hold 35
    # (at_sides, 2.1 m) lower-trunk yaw 3.9 deg for 1.3 (T/N threshold 3; 3 of 6 held frames N
    # with and without the strip) -> level II for IV; upper-trunk agreement 88 -> 94 %; IoU upper
    # arms .65/.61 -> .70/.68, 0 phantoms. Costs segment +0.52 ms per frame (bench_ab --reps 2,
    # quartiles -0.15 / +1.15; arm_strip itself ~0.17 ms min-of-7 on arms-at-sides frames).
    # OFF by default (0.054 is the value measured): levels +1 -1 on the quick seeds + seed 17,
    # the lean's upright -> forward shift, and over the 0.3 ms budget. 0 = off.
    arm_strip_breadth_ratio: float = 0.0
    arm_strip_min_out_px: int = 4
    arm_strip_min_out_share: float = 0.3
    arm_strip_behind_m: float = 0.02
    arm_strip_min_take_share: float = 0.25
    occluding_step_levels: float = 1.0
    occluding_step_gap_px: int = 2
    arm_corridor_grow_m: float = 0.015
    arm_corridor_max_length_ratio: float = round(1.25 * anth.UPPER_ARM_LENGTH_RATIO, 4)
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
