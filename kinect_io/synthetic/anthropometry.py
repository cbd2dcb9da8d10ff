"""Anthropometric proportions of the synthetic person (fractions of stature), each with its source."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SegmentRatios:
    """Body dimensions as fractions of stature H.

    Heights and segment lengths: Drillis, R. & Contini, R. (1966), "Body segment parameters",
    Rep. 1166-03, NYU School of Engineering and Science, as tabulated in Winter, D. A.,
    "Biomechanics and Motor Control of Human Movement", 4th ed., Wiley 2009, Fig. 4.1
    ("D&C" below). Waist height, depths, girths and head size are not in D&C: they are
    rounded ANSUR II means (Gordon, C. C. et al. 2014, "2012 Anthropometric Survey of U.S.
    Army Personnel", NATICK/TR-15/007; male / female means averaged, divided by the mean
    stature 1.756 m / 1.629 m) ("ANSUR" below). The paper itself cites Sanders & McCormick
    (1993) for waist and hips; their civilian tables agree with ANSUR to within ~0.01 H.
    The pipeline (woz_console/perception/anthropometry.py) uses the same waist/hip ratios.
    """

    # --- heights above the floor (D&C unless noted) ------------------------------------------
    eye_height: float = 0.936
    chin_height: float = 0.870
    shoulder_height: float = 0.818      # acromion
    chest_height: float = 0.720         # nipple line
    waist_height: float = 0.610         # omphalion; ANSUR (and Sanders & McCormick) ~0.60-0.62
    hip_height: float = 0.530           # greater trochanter / hip joint: the paper's "hips"
    knee_height: float = 0.285
    ankle_height: float = 0.039
    # --- breadths (D&C) ---------------------------------------------------------------------
    shoulder_breadth: float = 0.259     # across the shoulders (deltoids), D&C
    chest_breadth: float = 0.174        # D&C
    hip_breadth: float = 0.191          # D&C
    foot_breadth: float = 0.055         # D&C
    foot_length: float = 0.152          # D&C
    # --- segment lengths (D&C) --------------------------------------------------------------
    upper_arm_length: float = 0.186     # shoulder -> elbow
    forearm_length: float = 0.146       # elbow -> wrist
    hand_length: float = 0.108          # wrist -> fingertip
    # --- depths, girth radii, head (ANSUR, rounded) ------------------------------------------
    chest_depth: float = 0.140          # ANSUR chest depth ~0.25 m / 0.23 m
    waist_depth: float = 0.125          # ANSUR waist depth (omphalion) ~0.23 m / 0.20 m
    hip_depth: float = 0.135            # ANSUR buttock depth ~0.25 m / 0.23 m
    upper_arm_radius: float = 0.0270    # ANSUR biceps circumference (relaxed) ~0.30 m -> r = C/2pi
    forearm_radius: float = 0.0230      # ANSUR forearm circumference ~0.27 m (flexed) -> relaxed
    wrist_radius: float = 0.0150        # ANSUR wrist circumference ~0.165 m
    hand_breadth: float = 0.050         # ANSUR hand breadth ~0.089 m
    hand_thickness: float = 0.017       # ANSUR hand thickness at metacarpals ~0.03 m
    thigh_radius: float = 0.0480        # ANSUR thigh circumference ~0.60 m / 0.60 m (mid-thigh less)
    calf_radius: float = 0.0330         # ANSUR calf circumference ~0.38 m
    neck_radius: float = 0.0320         # ANSUR neck circumference ~0.38 m / 0.32 m
    head_breadth: float = 0.088         # ANSUR head breadth ~0.155 m / 0.148 m
    head_length: float = 0.112          # ANSUR head length ~0.198 m / 0.187 m


SEGMENT_RATIOS = SegmentRatios()


@dataclass(frozen=True)
class BodyShape:
    """One person's dimensions in metres (derived from SegmentRatios, stature and girth).

    girth scales breadths, depths and limb radii (not lengths): 0.85 slim .. 1.25 heavy.
    shoulder_hip scales shoulder vs hip breadth (>1 broader shoulders) for variety.
    """

    stature_m: float
    girth: float = 1.0
    shoulder_hip: float = 1.0
    ratios: SegmentRatios = SEGMENT_RATIOS

    def _h(self, name: str) -> float:
        return float(getattr(self.ratios, name)) * self.stature_m

    def _g(self, name: str) -> float:
        return float(getattr(self.ratios, name)) * self.stature_m * self.girth

    @property
    def shoulder_z_m(self) -> float:
        return self._h("shoulder_height")

    @property
    def chin_z_m(self) -> float:
        return self._h("chin_height")

    @property
    def waist_z_m(self) -> float:
        return self._h("waist_height")

    @property
    def hip_z_m(self) -> float:
        return self._h("hip_height")

    @property
    def knee_z_m(self) -> float:
        return self._h("knee_height")

    @property
    def ankle_z_m(self) -> float:
        return self._h("ankle_height")

    @property
    def upper_arm_m(self) -> float:
        return self._h("upper_arm_length")

    @property
    def forearm_m(self) -> float:
        return self._h("forearm_length")

    @property
    def hand_m(self) -> float:
        return self._h("hand_length")

    @property
    def shoulder_half_breadth_m(self) -> float:
        # Shoulder joint centres sit one upper-arm radius inside the deltoid breadth.
        return 0.5 * self._h("shoulder_breadth") * self.shoulder_hip ** 0.5 * self.girth ** 0.6 - self.upper_arm_r_m

    @property
    def chest_half_breadth_m(self) -> float:
        return 0.5 * self._g("chest_breadth") * self.shoulder_hip ** 0.5

    @property
    def chest_half_depth_m(self) -> float:
        return 0.5 * self._g("chest_depth")

    @property
    def waist_half_breadth_m(self) -> float:
        return 0.5 * self._g("hip_breadth") * 0.82 / self.shoulder_hip ** 0.3

    @property
    def waist_half_depth_m(self) -> float:
        return 0.5 * self._g("waist_depth")

    @property
    def hip_half_breadth_m(self) -> float:
        return 0.5 * self._g("hip_breadth") / self.shoulder_hip ** 0.5

    @property
    def hip_half_depth_m(self) -> float:
        return 0.5 * self._g("hip_depth")

    @property
    def upper_arm_r_m(self) -> float:
        return self._g("upper_arm_radius")

    @property
    def forearm_r_m(self) -> float:
        return self._g("forearm_radius")

    @property
    def wrist_r_m(self) -> float:
        return self._g("wrist_radius")

    @property
    def thigh_r_m(self) -> float:
        return self._g("thigh_radius")

    @property
    def calf_r_m(self) -> float:
        return self._g("calf_radius")

    @property
    def neck_r_m(self) -> float:
        return self._g("neck_radius")

    @property
    def head_radii_m(self) -> np.ndarray:
        """(half breadth, half length (front-back), half height) of the skull + face."""
        H = self.stature_m
        head_height = (1.0 - self.ratios.chin_height) * H
        return np.array([0.5 * self.ratios.head_breadth * H, 0.5 * self.ratios.head_length * H,
                         0.5 * head_height])

    @property
    def hand_half_breadth_m(self) -> float:
        return 0.5 * self._g("hand_breadth")

    @property
    def hand_half_thickness_m(self) -> float:
        return 0.5 * self._g("hand_thickness")

    @property
    def foot_length_m(self) -> float:
        return self._h("foot_length")

    @property
    def foot_half_breadth_m(self) -> float:
        return 0.5 * self._h("foot_breadth")
