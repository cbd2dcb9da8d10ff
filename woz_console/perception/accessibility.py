"""Paper II-G / Table II: NISA features -> accessibility level and finer scale, or UNKNOWN with a reason."""

from __future__ import annotations

from woz_console.perception.table_ii import accessibility_level, finer_scale
from woz_console.perception.types import UNKNOWN, Accessibility, NisaFeatures


def accessibility(features: NisaFeatures) -> Accessibility:
    """Level from the trunks and lean, finer scale from the combined arms (table_ii, never re-derived).

    A level needs both trunk orientations and the lean; without them it is UNKNOWN (never a
    guessed level). The finer scale also needs the arm pattern: when only the arms are unknown
    the level stands and ``finer`` is None, with the reason.
    """
    missing = [(name, f) for name, f in (("upper trunk", features.upper_trunk),
                                         ("lower trunk", features.lower_trunk),
                                         ("lean", features.lean)) if not f.known]
    if missing:
        return Accessibility(UNKNOWN, None, "; ".join(f"{n}: {f.reason or 'unknown'}" for n, f in missing))
    level = accessibility_level(features.upper_trunk.value, features.lower_trunk.value, features.lean.value)
    if not features.arms.known:
        return Accessibility(str(level), None, f"finer scale unknown: arms: {features.arms.reason}")
    return Accessibility(str(level), finer_scale(level, features.arms.value))
