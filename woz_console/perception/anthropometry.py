"""Anthropometric constants used by segmentation (paper II-C: waist/hip from stature; Table I sizes), each with its source."""

from __future__ import annotations

from dataclasses import dataclass

# --- Segment heights and lengths as fractions of stature H -------------------------------------
# Drillis, R. & Contini, R. (1966), "Body segment parameters", Rep. 1166-03, NYU School of
# Engineering; as tabulated in Winter, D. A., "Biomechanics and Motor Control of Human
# Movement", 4th ed., Wiley 2009, Fig. 4.1 (segment lengths as fractions of body height H).
SHOULDER_HEIGHT_RATIO = 0.818  # acromion height
CHIN_HEIGHT_RATIO = 0.870  # menton height (so top of head to chin = 0.130 H)
HEAD_TOP_TO_CHIN_RATIO = 0.130
ELBOW_HEIGHT_RATIO = 0.630
WRIST_HEIGHT_RATIO = 0.485
HIP_HEIGHT_RATIO = 0.530  # greater trochanter / hip joint height: the paper's "hip location"
KNEE_HEIGHT_RATIO = 0.285
SHOULDER_BREADTH_RATIO = 0.259  # biacromial width
CHEST_BREADTH_RATIO = 0.174
HIP_BREADTH_RATIO = 0.191
UPPER_ARM_LENGTH_RATIO = 0.186  # shoulder -> elbow
FOREARM_LENGTH_RATIO = 0.146  # elbow -> wrist
HAND_LENGTH_RATIO = 0.108  # wrist -> fingertip
FINGERTIP_HEIGHT_RATIO = WRIST_HEIGHT_RATIO - HAND_LENGTH_RATIO  # 0.377: arms hanging, fingers down

# Waist (omphalion) height is not in Drillis & Contini. The paper cites Sanders & McCormick
# (1993) [14] for it; their US civilian tables put waist height at about 0.60-0.62 of stature
# for both sexes (the ANSUR II 2012 survey, Gordon et al. 2014, gives the same ratio: male
# means ~1.06 m of 1.76 m, female ~1.01 m of 1.63 m). 0.610 is the mid value.
WAIST_HEIGHT_RATIO = 0.610

# Plausible adult stature range (the synthetic scene spans 1.50-1.95 m; 1st-99th percentile
# adults are ~1.45-2.00 m, Gordon et al. 2014): a measurement outside is a failed measurement.
STATURE_MIN_M = 1.40
# Mean adult stature (both sexes, ANSUR II 2012: male 1.755 m, female 1.629 m): only a
# provisional value while the start pose is checked without floor or feet in view.
STATURE_NOMINAL_M = 1.70
STATURE_MAX_M = 2.10

# A forearm's mean radius, elbow to wrist: ANSUR II (Gordon et al. 2014) forearm circumference
# ~0.24 (female) - 0.29 m (male) and wrist circumference ~0.15 - 0.18 m, i.e. radii 0.024 -
# 0.046 m; 0.035 m in between (the axis of a forearm lies this far behind its visible surface).
FOREARM_RADIUS_M = 0.035


@dataclass(frozen=True)
class SizeRange:
    """A physical size range (metres or square metres) of a body feature, 5th-95th percentile-ish."""

    low: float
    high: float


# --- Skin-region sizes for Table I (what the skin map shows of each part, frontal view) -------
# Head skin = face (+ ears) and the front of the neck down to the collar.
# Face breadth (bizygomatic) 5th pct female ~0.125 m, 95th pct male ~0.152 m; with the ears
# and neck sides showing the skin region is up to ~0.17 m wide (Gordon et al. 2014, ANSUR II:
# bizygomatic breadth, head breadth 0.14-0.165 m). Its height runs from the hairline (or the
# fringe: ~0.15 m above the chin at least, menton-crinion minus hair) to the collar (chin + up
# to ~0.12 m of neck): 0.15-0.34 m.
HEAD_SKIN_BREADTH_M = SizeRange(0.11, 0.17)
HEAD_SKIN_LENGTH_M = SizeRange(0.15, 0.34)

# Lower arm skin = forearm + hand below a short sleeve. Forearm + hand = (0.146 + 0.108) H
# = 0.38-0.50 m for H = 1.50-1.95 m; a short sleeve may also bare a few cm above the elbow
# (max ~0.60 m: the PCL frame's left forearm measures 0.55 m), foreshortening or occlusion by the other arm leaves as little as ~0.10 m.
# Breadth: wrist ~0.05 m, forearm ~0.07-0.08 m, hand seen flat ~0.09-0.10 m.
LOWER_ARM_SKIN_LENGTH_M = SizeRange(0.10, 0.60)
LOWER_ARM_SKIN_BREADTH_M = SizeRange(0.045, 0.10)
