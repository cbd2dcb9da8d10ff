"""Options and anthropometric constants of the ellipsoid fit (paper II-F): EllipsoidConfig, depth ratios, occluders.

Split out of ellipsoids.py unchanged (ef05785).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from kinect_io.body import PART_LABELS
from woz_console.perception.trunk_facing import FacingConfig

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

# Parts that can cover each rigid part from the camera (the arms in front of the trunks, a hand
# in front of the face): their enclosed pixels are filled before the moments (fill_occlusions).
_ARMS = tuple(int(PART_LABELS[n]) for n in ("left_upper_arm", "right_upper_arm", "left_lower_arm",
                                             "right_lower_arm"))
OCCLUDERS: Mapping[str, tuple[int, ...]] = {"upper_trunk": _ARMS, "lower_trunk": _ARMS,
                                            "head": _ARMS[2:]}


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
    # (oracle labels, seeds 2,3,6,9,11: lower-trunk agreement 87 % measured,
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
    # Measured (upright holds, oracle labels, the true vertical, tuning seeds
    # 3,5,7,11,12,17,23, 2 frames a hold, 296 frames): pitch error +0.95 +- 2.06 -> -0.01 +- 1.96
    # deg; with the paper's labels (per-hold replays, --quick seeds 3 and 5): start poses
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
    # fit's. Weight of the profile; 0 = moments only. Ours: equal weights (oracle
    # labels, one frame per hold; tuning seeds 1-5, 150 holds: trunk class agreement
    # upper 86.0 -> 91.3 %, lower 84.0 -> 91.3 %, level 85.3 -> 88.7 %; confirmed on seeds 6,
    # 8-12, 180 holds not used while developing: upper 86.1 -> 91.7 %, lower 91.7 -> 92.8 %,
    # level 85.6 -> 87.8 %; weights 0.3-0.7 within 3 points; the profile alone is worse on the
    # short lower trunk).
    facing_profile_weight: float = 0.5
    # Trunks whose front profile, when too few slices are bounded by the trunk's own contour
    # (arms across or beside the chest: docs/nisa_definitions.md's frontal plane is then hidden
    # at both flanks), is measured on the slices an arm bounds, each bisected where it crosses
    # the trunk's image midline (head -> lower trunk centroids, the axis clip_symmetric uses)
    # instead of between its contour points (trunk_facing._slices). () = off. Measured (frame
    # harness: fit + classify on cached held frames, 2 per hold of evaluate --poses 30, OFF ->
    # ('upper_trunk',)): ground-truth labels, tuning seeds 1-6, 8-14 (936 frames): upper-trunk
    # class right 885 -> 896 (11 gained: grasp_other_elbow 8, hand_to_chin 3; none lost), level
    # 900 -> 904 (none lost); the pipeline's labels, seeds 3, 5, 11, 12, 17 (348 frames): upper
    # trunk 305 -> 309 (5 gained, 1 lost: 2.8 -> 3.1 deg, truth 0.4), level 317 -> 314 (two
    # upper trunks read right expose a lower trunk read wrong: seed 11 hold 21, reach, T/N ->
    # N/N; the lost one). Off: the pipeline's arm pixels labelled trunk bias the midline rows
    # (grasp_other_elbow, seed 3 hold 11: -24 deg, truth -0.3; ground-truth labels -4.5).
    # evaluate.py (main e2e526c, paper row): --poses 30 --seed 17 94.1/88.2/0.911/94.4 % and
    # --quick --seed 3 91.7/91.7/0.818/100 % either way (reports identical but for timing).
    profile_midline_parts: tuple[str, ...] = ()
    # --- upper trunk with arms across the chest (upper_yaw, session 12) ---
    # Trunks whose yaw, when arms hide the chest's contour (fewer than shoulder_band_below_share
    # of the trunk's slices give its own front profile: forearms across the chest, grasping the
    # other elbow, a hand to the chin; also arms hanging beside the chest at its own depth: 143 of
    # 234 at_sides frames below, none changed class on ground-truth labels), comes from the
    # shoulders' band: the trunk's top shoulder_band_share of slices, above the forearms, its
    # slices that an upper arm bounds bisected at the trunk's image midline (trunk_facing,
    # top_share and midline_px).
    # docs/nisa_definitions.md measures the yaw by the frontal plane "or the shoulder line": the
    # band is the shoulders' line of the front profile. It is mixed with the moments at
    # shoulder_band_weight; moments past FacingConfig.max_yaw_deg with the chest hidden are the
    # arms' pixels the segmentation gave the trunk (a few of them turn the moments by 20-40 deg:
    # tuning seed 5 hold 10, grasp at 1.8 m, moments -21.7, truth -11.2, the band -10.7), so the
    # band alone. Ours, chosen offline on the estimators of the frames below (ground-truth /
    # pipeline labels, upper-trunk class right of 936 / 96): the top 0.3 of the slices, shoulders
    # to above mid-chest where crossed forearms and a grasped elbow lie lower (0.3: 920 / 91,
    # 0.4: 916 / 89, 0.5: 912 / 85, 0.6: 909 / 81: deeper bands reach the forearms); below 0.3
    # of the slices in the trunk's own profile (0.2: 919 / 91, 0.4: 921 / 91); weight 0.75 (0.5:
    # 911 / 91, 1.0: 912 / 89 -- the band alone scatters too; its errors and the moments' are
    # largely independent).
    # Measured (frame harness: fit + classify of cached held frames, 2 per hold, off -> on):
    # ground-truth labels and vertical, evaluate --poses 30 sets of tuning seeds 1-6, 8-14 (936
    # frames): upper-trunk class right 885 -> 918 (37 gained: grasp_other_elbow 58 -> 75 of 78,
    # hand_to_chin 65 -> 71, crossed_front 71 -> 76, reach 68 -> 74; 4 lost: hand_to_chin at
    # 1.9-2.4 m, T read 3.5-3.6 for 0.3 / -1.0, hands clasped at 3.3 m 15.3 for 8.2), level
    # 900 -> 908 (12 gained, 4 lost); the pipeline's labels and vertical, --quick sets of seeds
    # 3, 5, 11, 12 (96 frames): upper trunk 81 -> 90 (crossed_front 4 -> 8 of 8, grasp 4 -> 6,
    # one lost: at_sides leaning left at 3.1 m, -15.3 for -10.1), level 83 -> 89; --poses 30 sets
    # of seeds 12 and 17 (142 frames; 17 not used to choose): upper 124 -> 129 (7 gained, 2 lost:
    # hand to chin at 2.8 m 1.0 for -7.5, reach at 2.7 m 16.8 for 10.9), level 123 -> 125.
    # On the frames it serves (|truth| 4-20 deg), band yaw / true yaw 1.03 (moments 1.08), median
    # |error| 0.6 deg (moments 1.4; the pipeline's labels 0.8 and 1.7). () = off.
    shoulder_band_parts: tuple[str, ...] = ("upper_trunk",)
    shoulder_band_below_share: float = 0.3
    shoulder_band_share: float = 0.3
    shoulder_band_weight: float = 0.75
    # The band also (mixed at shoulder_band_weight, never alone) for an upper trunk whose own
    # profile has fewer than this share of its slices, with moments within the small-yaw range:
    # the pipeline's labels give the upper arms hanging beside the shoulders to the trunk, so its
    # shoulder rows look bounded by its own contour (tuning seed 17 hold 28, grasp at 3.0 m: 32
    # of 57 slices "clean", own profile -7.6, moments -12.0, truth -0.3; ground-truth labels 0 of
    # 56; the band 0.4). Measured (frame harness as above, shoulder_band_mix_share None -> 0.6 /
    # 0.7): the pipeline's labels, --poses 30 seeds 12 + 17: upper 129 -> 133 / 134 of 142, level
    # 125 -> 127 / 127 (none lost); --quick 3, 5, 11, 12: unchanged (90 / 96); ground-truth labels
    # (936): upper 918 -> 916 / 915 (lost: at_sides at 3.1 m and both_behind_back at 2.5 m read
    # -15.0..-15.7 for -8.9..-10.6; against main without the band 885 -> 915), level 908 -> 908 /
    # 907. evaluate.py paper row with 0.7 (level/finer/kappa/found): --poses 30 --seed 17
    # 94.1/88.2/.911/94.4 -> 97.1/91.2/.954/94.4 (upper-trunk agreement 94 -> 100 %); --poses 30
    # --seed 12 and --quick 3, 5, 7, 11, 12, 23 unchanged, 0 phantoms. None = off.
    shoulder_band_mix_share: float | None = 0.7
    facing: FacingConfig = field(default_factory=FacingConfig)
    # Parts whose points beyond max_points_per_part are the means of image-anchored s x s pixel
    # blocks (each weighted by its pixel count; block_points) instead of every s-th pixel: a
    # lattice keeps or drops a silhouette's edge columns depending on where the grid falls (the
    # same for every frame of a still pose, so the median of a hold's fits keeps the error), and
    # those columns are where a turned trunk's surface curves away, which carries its yaw (a
    # cylinder turned 35 deg at 2 m read 29.5 deg from all pixels, 24.5 on the lattice). Block
    # means use every pixel at about the lattice's cost. Oracle labels, tuning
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
    # The pelvis band also for a lower trunk whose own rows gave a front profile, when arms hide
    # an end of most of its rows (hands clasped in front of the belly, grasping the other elbow:
    # the few rows left bounded by its own contour -- above or below the forearms, 4-11 of them --
    # and the moments of a window of unknown place on the section read it by degrees off, where
    # the band below, 16-33 rows, measures it within ~1 deg). And a band with fewer rows than
    # pelvis_min_row_share is used when the lower trunk's own front profile (measured whatever its
    # moments read) agrees with it within pelvis_agree_deg: two measurements of one frontal plane
    # (hands on the hips: moments -26..-28 deg for -9.2, the band -9.0..-9.6 on 10-12 of 21 rows,
    # the trunk's own 9 rows -5..-8; a band reading -1.9 on 24 of 41 rows for a pelvis turned
    # -34.8 has no own profile to agree and is not used). Ours: 5 deg, about the axial rotation
    # the lumbar spine allows between the waist and the sacrum (~1-2 deg per segment, L3-S1:
    # White & Panjabi 1990), so the lower trunk and the pelvis face alike within it. None = off.
    # Measured (ground-truth labels, two frames per hold of evaluate --poses 30,
    # tuning seeds 1-6, 8-14: 1008 frames): lower-trunk class right 932 -> 947; of the 62 frames
    # whose yaw changed 57 moved nearer the truth, 5 farther; 16 classes right that were wrong,
    # one wrong (hands clasped at 3.1 m, -3.1 for -1.3).
    pelvis_yaw_when_profiled: bool = True
    pelvis_agree_deg: float | None = 5.0
    # A visible lower trunk (arms hide an end of fewer than pelvis_yaw_min_share of its rows)
    # takes the pelvis band's yaw too, when at least pelvis_min_row_share of the band's rows
    # measured it and the trunk's own fit (moments and profile) reads within this many degrees
    # of it. docs/nisa_definitions.md measures a trunk's yaw by its frontal plane "or the
    # shoulder / hip line": the band below the hip joints is the hip line's, and on a lower trunk
    # of only ~20-80 image rows its front profile reads a few degrees off where the band's does
    # not (ground-truth labels, 936 held frames, 2 per hold of evaluate --poses 30, tuning seeds
    # 1-6, 8-14: median |error| lower trunk's fit 1.1 deg, band 0.4 where it measured, 719 of
    # them). Within the tolerance the two are taken as one frontal plane; beyond it the trunk is
    # turned against its pelvis (or the band, past the small-yaw model, reads a turned one
    # small: 35-40 deg trunks read 4-15) and keeps its own fit. Ours: 8 deg, the lumbar spine's
    # axial rotation between waist and sacrum (pelvis_agree_deg, 5) plus the trunk fit's own
    # error (its 90th percentile on those frames, 3.0 deg). Measured (those frames; tolerance 3 /
    # 5 / 8 / 12: lower-trunk class right 904 / 914 / 919 / 921): lower trunk right 893 -> 919
    # of 936 (27 right that were wrong, 1 wrong: 0.6 read 4.3, reach at 3.4 m), level 890 -> 900;
    # the paper pipeline's own labels (cached held frames, seeds 3, 5, 11, 12, 276 frames):
    # lower trunk 254 -> 264, level 248 -> 252, none lost; upper trunk and arms unchanged.
    # Beyond the tolerance the band still counts when the trunk's own front profile (measured
    # whatever its moments read) agrees with it within pelvis_agree_deg, as for a band with few
    # rows: the pipeline's labels can turn the moments by tens of degrees (tuning seed 17, hands
    # behind the back at 3.0 m: moments 36.2, its own 21-row profile -7.8, the band -9.4, truth
    # -9.3). Cached frames, seeds 3, 5, 11, 12, 17 (348, the pipeline's labels): lower trunk right
    # 333 -> 335, level unchanged (317); ground-truth labels: no frame changed.
    # evaluate.py, paper row (HEAD 9799576 -> this): --poses 30 --seed 17 93.9/87.9/0.907 ->
    # 97.0/90.9/0.954 % (lower-trunk agreement 97 %), holds found 91.7 % either way; --quick
    # seeds 3, 5, 7, 11, 12, 23 unchanged (91.7, 66.7, 100, 100, 91.7, 100 %), 0 phantoms.
    # Tried and not kept: the band cut across the trunk's image axis when it leans sideways
    # (ground-truth labels lower trunk 919 -> 889, sideways leans 118 -> 88 of 128); the band
    # starting below the lower trunk's lowest row (the pipeline's labels 335 -> 338, ground truth
    # 919 -> 919 with 2 gained, 2 lost: a 35 deg hands-clasped trunk read 7).
    # None = off.
    pelvis_visible_agree_deg: float | None = 12.0
    # --- lower trunk's yaw from the pelvis band (lower_trunk_yaw.band_choice) ---
    # The tolerance above was 8 deg: the lumbar spine's rotation (5) plus the trunk fit's 90th
    # percentile error on ground-truth labels (3.0). On the pipeline's own labels the fit errs
    # more (held frames with |yaw| < 15 deg: 90th percentile 4.7 deg on seeds 3, 5, 11 at an
    # older segmentation, 9.3 on seed 12 at 099cd2f) while the band stays within 1.0 / 0.8 deg;
    # the band's own failure, a pelvis turned 25-40 deg read 3-15, lies 24-54 deg from the fit
    # on every such frame measured (5 of 200 frames with |yaw| >= 15 measured a band at all).
    # Ours: 12 deg = 5 + ~7 (between the two percentiles), for a visible trunk
    # (pelvis_visible_agree_deg) and, with pelvis_hidden_agree_deg, for a hidden one whose band
    # measured fewer than pelvis_min_row_share of its rows (there only the own-profile rule
    # applied: hands clasped in front, seed 12 hold 9, band -0.8 on 12 of 25 rows, its own
    # 9-row profile -15.3, fit -11.1, truth -1.4).
    # Either rule needs pelvis_fit_min_row_share of the band's rows (was pelvis_min_row_share,
    # 0.6, for the visible one): measured band error by share of rows measured (ground-truth
    # labels 936 frames + the pipeline's labels, seed 12, 70): shares 0.2-0.6 median 0.5-0.8 deg,
    # 90th percentile 1.1-1.6 deg but for turned pelvises (far from the fit); below 0.2 a
    # 1.2 deg pelvis read -6.8. Ours: 0.4, with a margin from 0.2.
    # A visible trunk's band measuring fewer rows than that (hands on the hips, a sideways lean:
    # its ends hidden) is measured again with those rows bisected where they cross the trunk's
    # image midline (pelvis_midline_band; trunk_facing._slices' midline_px, as
    # profile_midline_parts does for the upper trunk) and taken on the same two conditions,
    # before the own-profile rule (pelvis_agree_deg) may take the few-row band: tuning seed 5
    # --quick hold 7 (reach, leaning right, 2.7 m): band 4.2 / 6.4 on 6 / 3 of 20 rows, the own
    # profile agreeing with it, bisected 2.4 / 2.5 on 16 / 17, truth 1.2. Not for a hidden trunk:
    # its arms lie across the band's middle too (ground-truth labels, hands clasped at 1.3 m:
    # bisected 7.0 for -0.1, where the few-row band read 0.7 and its own profile agreed).
    # Measured (lower_trunk_yaw.band_choice; fit + classify, 2 held frames per hold of evaluate
    # --poses 30, one frame not the hold's median; before = 8 deg / no hidden tolerance / 0.6 /
    # no midline band): ground-truth labels, tuning seeds 1-6, 8-14 (936 frames): lower trunk
    # right 919 -> 931 (12 gained, none lost: grasp at 1.9 m -15.9 -> -5.8 for -7.0, hands on
    # hips at 1.1 m -3.6 -> -1.7 for -0.9, reach at 3.4 m -5.9 -> -0.5 for -1.3), level 900 ->
    # 908, other features unchanged; the pipeline's labels (380 frames: seeds 12, 17 at
    # 099cd2f; seeds 3, 5, 11 and seed 5 --quick at an older segmentation): lower trunk 363 ->
    # 373 (10 gained, none lost), level 341 -> 349, finer 273 -> 281, upper trunk, lean and
    # arms unchanged. fit_parts +0.0 / +1.7 ms (paired medians, seeds 12 / 17's cached frames).
    # evaluate.py, paper row, level / finer / kappa (099cd2f -> this): --quick --seed 5 75.0 /
    # 75.0 / 0.586 -> 83.3 / 83.3 / 0.700 (hold 7), --seed 11 81.8 / 81.8 / 0.607 -> 90.9 /
    # 90.9 / 0.792 (hold 3); --poses 30 --seed 12 84.8 / 84.8 / 0.747 -> 87.9 / 87.9 / 0.793
    # (lower-trunk agreement 100 %); --quick seeds 3, 7, 12, 23 and --poses 30 --seed 17
    # unchanged; holds found unchanged, 0 phantoms.
    # None / False = off.
    pelvis_hidden_agree_deg: float | None = 12.0
    pelvis_fit_min_row_share: float = 0.4
    pelvis_midline_band: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.facing, Mapping):  # a TOML table [ellipsoids.facing]
            from woz_console.perception.classification_config import config_from_mapping
            object.__setattr__(self, "facing", config_from_mapping(FacingConfig, self.facing,
                                                                   origin="[ellipsoids] facing"))
