"""combine_fits carries how the fits measured a trunk yaw (the pelvis band's note) into the static pose."""

import dataclasses

import numpy as np

from woz_console.perception.nisa_features import combine_fits, combined_arms, orientation_from_yaw
from woz_console.perception.types import EllipsoidModel, Feature, NisaFeatures

UP = np.array([0.0, -1.0, 0.0])
PELVIS = "yaw from the pelvis band below (14 of 16 rows): arms hide the ends of most of its own rows"


def _features(yaw_l: float, note: str = "") -> NisaFeatures:
    left = right = Feature("N", measure_m=0.0)
    lower = orientation_from_yaw(yaw_l)
    return NisaFeatures(upper_trunk=orientation_from_yaw(1.0),
                        lower_trunk=dataclasses.replace(lower, reason=note) if note else lower,
                        lean=Feature("upright", measure_deg=0.0), arm_left=left, arm_right=right,
                        arms=combined_arms(left, right))


def test_the_pelvis_note_survives_the_median_and_says_on_how_many_fits():
    empty = EllipsoidModel(parts={})
    fits = [(_features(2.0, PELVIS), empty), (_features(10.0), empty), (_features(1.0, PELVIS), empty)]
    f = combine_fits(fits, up_cam=UP)
    assert f.lower_trunk.measure_deg == 2.0 and f.lower_trunk.value == "T"
    assert f.lower_trunk.reason == f"2 of 3 fits: {PELVIS}"
    assert f.upper_trunk.reason == ""  # no fit noted it: no note


def test_no_note_when_no_fit_was_noted():
    empty = EllipsoidModel(parts={})
    f = combine_fits([(_features(2.0), empty), (_features(4.0), empty)], up_cam=UP)
    assert f.lower_trunk.reason == "" and f.lower_trunk.measure_deg == 3.0
