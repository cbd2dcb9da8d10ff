"""When the lower trunk takes its pelvis band's yaw (lower_trunk_yaw): the fit's tolerance, the row share, the midline-bisected band."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from woz_console.perception.ellipsoid_config import EllipsoidConfig
from woz_console.perception.lower_trunk_yaw import band_choice
from woz_console.perception.trunk_facing import FacingEstimate, FacingFailure

# the rules before session 12: visible 8 deg, no fit tolerance for a hidden trunk, 0.6 of the rows, no midline band
BEFORE = EllipsoidConfig(pelvis_visible_agree_deg=8.0, pelvis_hidden_agree_deg=None, pelvis_fit_min_row_share=0.6,
                         pelvis_midline_band=False)
NORMAL = np.array([0.0, 0.0, -1.0])


def _band(yaw_deg, n_rows):
    return FacingEstimate(yaw_deg=yaw_deg, normal_cam=NORMAL, n_rows=n_rows, shape_factor=0.5)


def _no_profile():
    return FacingFailure("no own rows")


def _why(band, n_band, fit_deg, *, hidden, config=EllipsoidConfig(), own=_no_profile, bisected=None):
    agree = config.pelvis_hidden_agree_deg if hidden else config.pelvis_visible_agree_deg
    choice = band_choice(band, n_band, fit_deg, hidden=hidden, agree_deg=agree, own_profile=own,
                         midline_band=bisected, config=config)
    return None if choice is None else choice[1]


def test_a_hidden_trunks_band_with_half_its_rows_counts_near_the_fit_not_far_from_it():
    # hands clasped in front (tuning seed 12 hold 9, the pipeline's labels): band -0.8 on 12 of
    # 25 rows, the trunk's fit -11.1, its own profile -15.3 (no agreement), truth -1.4
    own = lambda: _band(-15.3, 9)  # noqa: E731
    assert "fit agrees" in _why(_band(-0.8, 12), 25, -11.1, hidden=True, own=own)
    assert _why(_band(-0.8, 12), 25, -11.1, hidden=True, own=own, config=BEFORE) is None
    # a turned pelvis read small by the band (-34.8 read -2.8 on 23 of 41 rows, fit -27.2): not taken
    assert _why(_band(-2.8, 23), 41, -27.2, hidden=True) is None


def test_a_band_needs_its_share_of_rows_else_a_visible_trunk_tries_it_bisected_at_the_midline():
    cfg = EllipsoidConfig()
    n_band = 20
    few = int(np.ceil(cfg.pelvis_fit_min_row_share * n_band)) - 1
    assert _why(_band(1.0, few), n_band, 3.0, hidden=False) is None
    assert "fit agrees" in _why(_band(1.0, few + 1), n_band, 3.0, hidden=False)
    # too few rows (hands on the hips hide its ends): the bisected band, on the same terms, before
    # the own profile's agreement with the few-row band (tuning seed 5 --quick hold 7, reach,
    # leaning right: band 4.2 on 6 of 20 rows, own profile 4.4, bisected 2.4 on 16, truth 1.2)
    calls = []

    def bisected(yaw=2.4, rows=16):
        calls.append(1)
        return _band(yaw, rows)

    own = lambda: _band(4.4, 24)  # noqa: E731
    assert "midline" in _why(_band(4.2, 6), n_band, 3.3, hidden=False, own=own, bisected=bisected)
    assert "profile agrees" in _why(_band(4.2, 6), n_band, 3.3, hidden=False, own=own,
                                    bisected=lambda: _band(2.4, few))  # bisected, still too few
    assert "profile agrees" in _why(_band(4.2, 6), n_band, 3.3, hidden=False, own=own,
                                    bisected=lambda: _band(-20.0, 16))  # bisected, far from the fit
    # not for a hidden trunk (its arms lie across the band's middle), nor when the band had rows enough
    calls.clear()
    _why(_band(4.2, 6), n_band, 3.3, hidden=True, own=own, bisected=bisected)
    _why(_band(4.2, 16), n_band, 3.3, hidden=False, own=own, bisected=bisected)
    _why(_band(4.2, 6), n_band, 3.3, hidden=False, own=own, bisected=bisected, config=BEFORE)
    assert calls == []
    assert "midline" in _why(FacingFailure("none"), n_band, 3.3, hidden=False, bisected=bisected)


def test_seeded_round_trip_grasp_whose_fit_reads_the_lower_trunk_turned_twice_as_far():
    # tuning seed 10 hold 20 (grasping the other elbow, leaning right, 1.9 m), ground-truth labels:
    # true lower-trunk yaw -7.0 (N); its fit -15.9 (A), the band -5.8 on 18 of 29 rows (9 deg apart)
    from seeded_trunk_class import trunk_classes

    gt, classes = trunk_classes(10, 4425, "lower_trunk", (BEFORE, EllipsoidConfig()))
    assert gt.lower_trunk == "N" and gt.arm_config == "grasp_other_elbow"
    assert classes == ["A", "N"], classes


def test_seeded_round_trip_hands_on_hips_hiding_the_band_ends_uses_the_bisected_band():
    # tuning seed 2 hold 35 (hands on the hips, 1.1 m), ground-truth labels: true yaw -0.9 (T); the
    # hands bound every band row (0 of 49 measured), its fit -3.6 (N); bisected at the midline -1.7
    from seeded_trunk_class import trunk_classes

    gt, classes = trunk_classes(2, 7710, "lower_trunk",
                                (BEFORE, EllipsoidConfig(pelvis_midline_band=False), EllipsoidConfig()))
    assert gt.lower_trunk == "T" and gt.arm_config == "hands_on_hips"
    assert classes == ["N", "N", "T"], classes
