"""NISA vocabulary and the paper's Table II: trunk orientations, lean and arms -> level and finer scale."""

from __future__ import annotations

from enum import StrEnum


class Orientation(StrEnum):
    """Trunk orientation or arm position class (paper II-A)."""

    T = "T"  # Toward
    N = "N"  # Neutral
    A = "A"  # Away


class Lean(StrEnum):
    """Trunk lean (paper II-A)."""

    UPRIGHT = "upright"
    FORWARD = "forward"
    BACK = "back"
    LEFT = "left"
    RIGHT = "right"


class Level(StrEnum):
    """Accessibility level of the position accessibility scale (paper II-G)."""

    I = "I"  # noqa: E741 - the paper's name
    II = "II"
    III = "III"
    IV = "IV"


def combine_arms(arm_left: Orientation | str, arm_right: Orientation | str) -> Orientation:
    """Combine the two arms into the arm pattern of Table II.

    Rule (ours; the paper gives none): T if either arm is T, else A if either arm is A,
    else N. It reproduces every row of the paper's Table III, e.g. Fig. 4(b) (hand on head = T,
    other arm behind = A) -> T, finer 12.
    """
    left, right = Orientation(arm_left), Orientation(arm_right)
    if Orientation.T in (left, right):
        return Orientation.T
    if Orientation.A in (left, right):
        return Orientation.A
    return Orientation.N


# Table II, "Finer-Scaling": the lowest finer value of each level (its arm-A entry).
_FINER_BASE = {Level.IV: 10, Level.III: 7, Level.II: 4, Level.I: 1}
_ARM_OFFSET = {Orientation.A: 0, Orientation.N: 1, Orientation.T: 2}


def accessibility_level(upper_trunk: Orientation | str, lower_trunk: Orientation | str,
                        lean: Lean | str) -> Level:
    """Table II, "Accessibility Level" from the upper/lower trunk orientations and lean.

    T/T with any lean -> IV; T/N or N/T -> IV when upright or leaning forward, III otherwise;
    N/N, A/N, N/A, T/A, A/T -> II; A/A -> I.
    """
    upper, lower, lean = Orientation(upper_trunk), Orientation(lower_trunk), Lean(lean)
    pair = {upper, lower}
    if upper == lower == Orientation.T:
        return Level.IV
    if pair == {Orientation.T, Orientation.N}:
        return Level.IV if lean in (Lean.UPRIGHT, Lean.FORWARD) else Level.III
    if upper == lower == Orientation.A:
        return Level.I
    return Level.II


def finer_scale(level: Level | str, arms: Orientation | str) -> int:
    """Table II, "Finer-Scaling": 1-12 from the level and the combined arm pattern."""
    return _FINER_BASE[Level(level)] + _ARM_OFFSET[Orientation(arms)]


def classify(upper_trunk: str, lower_trunk: str, lean: str, arm_left: str,
             arm_right: str) -> tuple[Level, int, Orientation]:
    """Level, finer scale and combined arm pattern for one static pose (Table II)."""
    arms = combine_arms(arm_left, arm_right)
    level = accessibility_level(upper_trunk, lower_trunk, lean)
    return level, finer_scale(level, arms), arms
