"""Thresholds of segmentation step 2: the start pose, stature and the vertical (paper II-C), with their derivations."""

from __future__ import annotations

from dataclasses import dataclass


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
    # Session 8: with the upper trunk's centre from the anthropometric depth (EllipsoidConfig.
    # anthropometric_centre_parts; oracle-label lean bias +0.95 -> -0.01 deg) and this on, seed
    # 23's paper row equals the default's (91.7/91.7/0.846/100 %) but seed 7's loses hold 2
    # (hands_clasped_front, 1.6 m; found 91.7 -> 83.3 %, one phantom, lower-trunk IoU .87 ->
    # .79): the lean no longer blocks it, the segmentation under the new vertical does.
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
