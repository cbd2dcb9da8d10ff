"""Thresholds of segmentation steps 3-4: the skin map, lower-arm fragments and the Table I cases (paper II-D-1, Table I), with their derivations."""

from __future__ import annotations

import math
from dataclasses import dataclass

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
    # ... and an elongated piece (eccentricity >= min_eccentricity) lies along that axis too,
    # within max_axis_angle_deg: a hand continuing the forearm is elongated along it (hand length
    # 0.108 H vs breadth 0.058 H, Drillis & Contini 1966). A rim of mixed colour -- the pixels
    # on a silhouette edge where a shirt meets the background blend to a skin-like chroma -- is
    # a thin curve along the outline, across the arm's axis where it passes the forearm's end.
    # Tuning seed 11 hold 14 (at sides, 3.5 m; 170 frames, skin components' boxes): the sleeve's
    # outline past the elbow end was joined to the lower arm, its box 6-15 px wider and 6 px
    # taller; edges > 6 px off their median, left x0 22 -> 2, right x1 16 -> 2, right y0 40 -> 24
    # (pieces joined 106 -> 68); seed 5 hold 20 (3.1 m): joins 165 -> 160, box edges unchanged.
    piece_axis_aligned: bool = True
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
