"""The full-resolution growth adds limb ends beyond the refined silhouette, not a pixel along its border."""

import numpy as np

from woz_console.perception.foreground_growth import add_limb_ends
from woz_console.perception.segmentation_config import ForegroundConfig

CFG = ForegroundConfig()


def _arm_and_hand(shift=(0, 0)):
    """A refined forearm (keep, 20 x 60 px at rows 10-70) and a growth that widens it by one
    pixel all round plus a 3 px hand hanging 25 px below it (rows 70-95)."""
    grown = np.zeros((110, 60), bool)
    grown[9:71, 19:41] = True  # the forearm, one pixel wider on every side
    grown[70:95, 29:32] = True  # the hand
    keep = np.zeros((62, 20), bool)
    keep[1:61, :] = True  # rows 10-70, columns 20-40 of grown's box
    return keep, grown, (9, 20)


def test_the_hand_is_added_and_the_border_pixels_are_not():
    keep, grown, at = _arm_and_hand()
    out = add_limb_ends(keep, grown, at, CFG, ds=2)
    placed = np.zeros_like(grown)
    placed[at[0]:at[0] + keep.shape[0], at[1]:at[1] + keep.shape[1]] = keep
    assert np.array_equal(out & placed, placed)  # the refined silhouette stays whole
    assert out[75:95, 29:32].all()  # the hand, past the band
    assert out[70:75, 29:32].all()  # ... and its neck to the forearm
    # the one-pixel widening along the forearm's sides and top is not added
    assert not out[:, 19].any() and not out[:, 40].any() and not out[9].any()
    assert not (out & ~grown).any()


def test_a_growth_that_only_widens_the_border_adds_nothing():
    keep, grown, at = _arm_and_hand()
    grown[70:95] = False
    grown[9:71, 19:41] = True
    grown[9:73, 17:43] = True  # three pixels wider everywhere: within the band (ds + 1 = 3)
    out = add_limb_ends(keep, grown, at, CFG, ds=2)
    placed = np.zeros_like(grown)
    placed[at[0]:at[0] + keep.shape[0], at[1]:at[1] + keep.shape[1]] = keep
    assert np.array_equal(out, placed)
    # the whole growth is taken when the band is narrower than the widening (the test can fail)
    from dataclasses import replace
    wide = add_limb_ends(keep, grown, at, replace(CFG, limb_end_band_px=1), ds=2)
    assert (wide & ~placed).sum() > 0.5 * (grown & ~placed).sum()
