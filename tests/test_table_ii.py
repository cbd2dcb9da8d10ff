"""Table II exhaustively, and the arm-combination rule against the paper's Table III."""

import itertools

import pytest

from woz_console.perception.table_ii import (Lean, Level, Orientation, accessibility_level,
                                             classify, combine_arms, finer_scale)

T, N, A = Orientation.T, Orientation.N, Orientation.A

# Written out from the paper's Table II row by row (not derived from the code under test).
EXPECTED_LEVEL = {
    (T, T): {lean: "IV" for lean in Lean},
    (T, N): {"upright": "IV", "forward": "IV", "back": "III", "left": "III", "right": "III"},
    (N, T): {"upright": "IV", "forward": "IV", "back": "III", "left": "III", "right": "III"},
    **{pair: {lean: "II" for lean in Lean} for pair in [(N, N), (A, N), (N, A), (T, A), (A, T)]},
    (A, A): {lean: "I" for lean in Lean},
}
EXPECTED_FINER = {"IV": {"T": 12, "N": 11, "A": 10}, "III": {"T": 9, "N": 8, "A": 7},
                  "II": {"T": 6, "N": 5, "A": 4}, "I": {"T": 3, "N": 2, "A": 1}}


@pytest.mark.parametrize("upper,lower,lean,arms",
                         list(itertools.product(Orientation, Orientation, Lean, Orientation)))
def test_every_combination(upper, lower, lean, arms):
    level = accessibility_level(upper, lower, lean)
    assert level == EXPECTED_LEVEL[(upper, lower)][lean.value]
    assert finer_scale(level, arms) == EXPECTED_FINER[level.value][arms.value]


def test_combination_count():
    assert len(list(itertools.product(Orientation, Orientation, Lean, Orientation))) == 135


@pytest.mark.parametrize("left,right,combined", [
    (T, T, T), (T, N, T), (T, A, T), (N, T, T), (A, T, T),
    (A, A, A), (A, N, A), (N, A, A), (N, N, N)])
def test_combine_arms_rule(left, right, combined):
    assert combine_arms(left, right) == combined


# Paper Table III (our method's column) with the arm descriptions of Section III-A.
TABLE_III = [
    # fig, upper, lower, lean, left arm, right arm, level, finer
    ("4a", T, T, "upright", T, N, "IV", 12),   # hand to chin resting on the other arm
    ("4b", N, T, "upright", T, A, "IV", 12),   # hand on head, other arm behind the trunk
    ("4c", N, N, "upright", N, N, "II", 5),    # arms at the sides
    ("4d", T, T, "forward", T, T, "IV", 12),   # leaning forward, arms crossed
    ("4e", N, T, "forward", A, A, "IV", 10),   # leaning forward, both arms behind the trunks
    ("4f", A, A, "upright", N, N, "I", 2),     # arms at the sides
    ("4g", T, T, "upright", T, T, "IV", 12),   # one hand grasping the other elbow
    ("4h", N, T, "left", T, T, "III", 9),      # leaning left, arms crossed
]


@pytest.mark.parametrize("fig,upper,lower,lean,left,right,level,finer", TABLE_III)
def test_reproduces_table_iii(fig, upper, lower, lean, left, right, level, finer):
    got_level, got_finer, _ = classify(upper, lower, lean, left, right)
    assert (got_level, got_finer) == (Level(level), finer), fig


def test_rejects_unknown_values():
    with pytest.raises(ValueError):
        accessibility_level("X", "T", "upright")
    with pytest.raises(ValueError):
        finer_scale("V", "T")
