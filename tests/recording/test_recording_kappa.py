"""Cohen's kappa and Table IV against hand-computed examples, including the degenerate one-class case."""

from __future__ import annotations

import pytest

from woz_console.recording.agreement import (agreement_table, cohens_kappa, confusion_matrix,
                                             landis_koch_band)


def test_textbook_two_class_example():
    # 50 items: yes/yes 20, yes/no 5, no/yes 10, no/no 15.
    # p_o = 35/50 = 0.70; rater a says yes 25/50, b 30/50: p_e = .5*.6 + .5*.4 = 0.50; kappa = 0.2/0.5 = 0.40
    a = ["yes"] * 25 + ["no"] * 25
    b = ["yes"] * 20 + ["no"] * 5 + ["yes"] * 10 + ["no"] * 15
    k = cohens_kappa(a, b)
    assert (k.p_observed, k.p_expected) == (pytest.approx(0.70), pytest.approx(0.50))
    assert k.kappa == pytest.approx(0.40) and k.band == "fair"


def test_three_levels_by_hand():
    # p_o = 4/6; marginals a: I 2, II 2, III 2; b: I 2, II 3, III 1 -> p_e = (4 + 6 + 2)/36 = 1/3
    # kappa = (2/3 - 1/3) / (2/3) = 0.5
    a = ["I", "I", "II", "II", "III", "III"]
    b = ["I", "II", "II", "II", "III", "I"]
    assert cohens_kappa(a, b).kappa == pytest.approx(0.5)
    assert cohens_kappa(a, b).band == "moderate"


def test_perfect_chance_and_worse_than_chance():
    assert cohens_kappa(["I", "II", "IV"], ["I", "II", "IV"]).kappa == pytest.approx(1.0)
    assert cohens_kappa(["x", "x", "y", "y"], ["x", "y", "x", "y"]).kappa == pytest.approx(0.0)
    k = cohens_kappa(["x", "y"], ["y", "x"])
    assert k.kappa == pytest.approx(-1.0) and k.band == "poor"


def test_degenerate_one_class_is_undefined_not_a_number():
    # both raters put all items in IV: p_o = p_e = 1, kappa = 0/0
    k = cohens_kappa(["IV"] * 5, ["IV"] * 5)
    assert k.kappa is None and k.p_observed == 1.0 and k.band == "undefined"
    assert "undefined" in k.reason and "'IV'" in k.reason
    # only one rater uses one class: defined, here exactly chance: p_o = 0.75 = p_e
    k1 = cohens_kappa(["IV"] * 4, ["IV", "IV", "IV", "II"])
    assert k1.kappa == pytest.approx(0.0)
    assert cohens_kappa([], []).kappa is None
    with pytest.raises(ValueError):
        cohens_kappa(["I"], [])


@pytest.mark.parametrize("kappa,band", [(-0.01, "poor"), (0.0, "slight"), (0.20, "slight"), (0.21, "fair"),
                                        (0.40, "fair"), (0.45, "moderate"), (0.60, "moderate"),
                                        (0.80, "substantial"), (0.804, "substantial"), (0.81, "almost perfect"),
                                        (1.0, "almost perfect")])
def test_landis_koch_bands(kappa, band):
    # the paper: 0.80 "substantial", 0.45 "moderate" (Section III-C-2)
    assert landis_koch_band(kappa) == band


def test_table_iv_rates_confusion_and_unknown():
    sys_l = ["IV", "IV", "II", "I", "UNKNOWN"]
    sys_f = [11, 12, 5, 2, None]
    cod_l = ["IV", "IV", "II", "II", "IV"]
    cod_f = [11, 11, 5, 5, 10]
    t = agreement_table(sys_l, sys_f, cod_l, cod_f)
    assert t.n == 5 and t.level_pct == pytest.approx(60.0) and t.finer_pct == pytest.approx(40.0)
    assert t.categories == ("I", "II", "III", "IV", "UNKNOWN")
    assert t.confusion[0] == (0, 1, 0, 0, 0)  # system I, coder II
    assert t.confusion[4] == (0, 0, 0, 1, 0)  # system UNKNOWN, coder IV
    assert t.balance_coder == {"IV": 3, "II": 2}
    text = t.format()
    assert "60.0%" in text and "TABLE IV" in text and "confusion" in text
    assert confusion_matrix(["a", "b"], ["b", "b"], ["a", "b"]) == [[0, 1], [0, 1]]
