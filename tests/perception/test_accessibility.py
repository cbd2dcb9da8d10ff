"""Features -> accessibility [Table II via table_ii]: known, arms unknown, trunk unknown."""

from woz_console.perception.accessibility import accessibility
from woz_console.perception.types import UNKNOWN, Feature, NisaFeatures


def _f(upper="T", lower="N", lean="back", left="N", right="A", arms="A"):
    return NisaFeatures(*(Feature(v, reason="" if v != UNKNOWN else "hidden")
                          for v in (upper, lower, lean, left, right, arms)))


def test_level_and_finer_from_table_ii():
    a = accessibility(_f())
    assert (a.level, a.finer) == ("III", 7)
    a = accessibility(_f(lean="forward", arms="T"))
    assert (a.level, a.finer) == ("IV", 12)
    a = accessibility(_f(upper="A", lower="A", arms="N"))
    assert (a.level, a.finer) == ("I", 2)


def test_unknown_arms_keep_the_level_but_not_the_finer_scale():
    a = accessibility(_f(arms=UNKNOWN))
    assert a.level == "III" and a.finer is None and "arms" in a.reason


def test_unknown_trunk_is_unknown_level_with_reason():
    a = accessibility(_f(lower=UNKNOWN))
    assert a.level == UNKNOWN and a.finer is None and "lower trunk" in a.reason and not a.known
