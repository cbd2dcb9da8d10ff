"""Re-joining a lower arm split at the wrist (skin_fragments): constructed masks at a known depth."""

import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.segmentation_config import FragmentConfig, SegmentationConfig
from woz_console.perception.skin_fragments import rejoin_fragments
from woz_console.perception.skin_regions import classify_skin_regions

INTR = CameraIntrinsics(fx=525.0, fy=525.0, cx=319.5, cy=239.5, width=640, height=480)
Z = 2.0  # metres: 1.5 cm is ~4 px, a forearm 0.25 m ~ 66 px, a hand 0.19 m ~ 50 px


def _scene(gap_px=3, hand_dx=0, hand_depth=Z):
    skin = np.zeros((480, 640), bool)
    depth = np.zeros((480, 640), np.float32)
    skin[200:266, 300:312] = True  # forearm, hanging: 66 x 12 px
    depth[200:266, 300:312] = Z
    y0 = 266 + gap_px
    skin[y0:y0 + 30, 302 + hand_dx:308 + hand_dx] = True  # the hand below it: 30 x 6 px (a small piece)
    depth[y0:y0 + 30, 302 + hand_dx:308 + hand_dx] = hand_depth
    return skin, depth


def test_a_hand_split_off_at_the_wrist_is_joined_to_its_forearm():
    skin, depth = _scene()
    joined, n = rejoin_fragments(skin, depth, INTR)
    assert n == 1 and joined[skin].all()
    assert (joined & ~skin).sum() <= 3 * 6  # a thin bridge only
    regions = classify_skin_regions(joined, depth, INTR)
    big = max(regions.regions, key=lambda r: r.n_pixels)
    assert big.box.y0 == 200 and big.box.y1 == 266 + 3 + 30  # the whole limb, hand included


def test_pieces_too_far_beside_or_at_another_depth_stay_apart():
    for kw in ({"gap_px": 12}, {"gap_px": 22}, {"hand_dx": 40, "gap_px": -30}, {"hand_depth": Z - 0.3}):
        skin, depth = _scene(**kw)
        if kw.get("gap_px") == 12:
            depth[266:278, 300:312] = Z  # read, but not skin: 3 cm of sleeve or strap, not a wrist gap
        joined, n = rejoin_fragments(skin, depth, INTR)
        assert n == 0 and (joined == skin).all(), kw


# the session-6 rules whatever the defaults (FragmentConfig: gap_m, missing_gap_m, at_end_depth)
S6 = SegmentationConfig(fragments=FragmentConfig(gap_m=0.022, missing_gap_m=0.03, at_end_depth=True))


def test_a_wrist_whose_readings_were_lost_is_bridged_further():
    # 10 px = 3.8 cm at 2 m: beyond a strap's gap_m (2.2 cm, 5.8 px) when the gap is read, within
    # gap_m + missing_gap_m when the sensor has no readings there (FragmentConfig.missing_gap_m)
    skin, depth = _scene(gap_px=10)
    joined, n = rejoin_fragments(skin, depth, INTR, config=S6)
    assert n == 1 and joined[skin].all()
    depth[266:276, 300:312] = Z  # the same gap read (a non-skin sleeve): apart
    assert rejoin_fragments(skin, depth, INTR, config=S6)[1] == 0
    cfg = SegmentationConfig(fragments=FragmentConfig(gap_m=0.022, missing_gap_m=0.0))
    assert rejoin_fragments(*_scene(gap_px=10), INTR, config=cfg)[1] == 0


def test_a_forearm_slanting_towards_the_camera_is_judged_at_its_end():
    # the forearm's readings run from Z + 0.25 m (elbow) to Z (wrist): its median is 0.12 m
    # behind the hand, its end within a few cm (FragmentConfig.max_depth_step_m)
    skin, depth = _scene()
    depth[200:266, 300:312] = np.linspace(Z + 0.25, Z, 66, dtype=np.float32)[:, None]
    joined, n = rejoin_fragments(skin, depth, INTR, config=S6)
    assert n == 1 and joined[skin].all()
    # (judged at the whole forearm's median, session 4's rule, it stays apart: the test can fail)
    old = SegmentationConfig(fragments=FragmentConfig(gap_m=0.022, missing_gap_m=0.03, at_end_depth=False))
    assert rejoin_fragments(skin, depth, INTR, config=old)[1] == 0
    depth[269:299, 302:308] = Z - 0.15  # a hand 15 cm in front of that end: not its wrist
    assert rejoin_fragments(skin, depth, INTR, config=S6)[1] == 0


def test_can_be_switched_off():
    skin, depth = _scene()
    cfg = SegmentationConfig(fragments=FragmentConfig(enabled=False))
    joined, n = rejoin_fragments(skin, depth, INTR, config=cfg)
    assert n == 0 and joined is skin


def test_one_labelling_serves_both_steps_when_nothing_was_joined():
    # segmentation can label the skin once: rejoin_fragments then returns the very mask it was
    # given when it joined nothing, so classify_skin_regions may reuse the same components.
    from woz_console.perception.skin_regions import skin_components
    for kw in ({"gap_px": 12}, {}):
        skin, depth = _scene(**kw)
        comps = skin_components(skin)
        joined, n = rejoin_fragments(skin, depth, INTR, components=comps)
        assert n == rejoin_fragments(skin, depth, INTR)[1]
        if n == 0:
            assert joined is skin
            shared = classify_skin_regions(joined, depth, INTR, components=comps)
        else:
            shared = classify_skin_regions(joined, depth, INTR)
        alone = classify_skin_regions(joined, depth, INTR)
        assert (shared.mask == alone.mask).all() and len(shared.regions) == len(alone.regions)
        for a, b in zip(shared.regions, alone.regions):
            assert (a.mask == b.mask).all() and a.case == b.case and a.box == b.box and a.depth_m == b.depth_m
    assert skin_components(np.zeros((4, 4), bool)).box[2] == 0


def test_a_piece_is_judged_at_its_median_depth_whatever_its_farthest_readings():
    # The medians are skipped only when no piece can be small at its nearest reading; a hand
    # with a few far readings (mixed pixels at its edge, 5 m: it would not be small there) is
    # small at its median depth and joined.
    skin, depth = _scene()
    depth[266 + 3:266 + 3 + 4, 302:308] = Z + 3.0  # 24 of its 180 px
    depth[200:204, 300:312] = Z + 3.0  # and 48 of the forearm's 792
    joined, n = rejoin_fragments(skin, depth, INTR)
    assert n == 1 and joined[skin].all()
    # a forearm and a piece too large to be small at its nearest reading: the very mask back
    skin2, depth2 = _scene()
    skin2[266:, :] = False  # (no hand)
    skin2[300:340, 300:340] = True
    depth2[300:340, 300:340] = Z
    joined2, n2 = rejoin_fragments(skin2, depth2, INTR)
    assert n2 == 0 and joined2 is skin2


def test_a_rim_across_the_forearms_end_is_not_joined_but_a_hand_along_it_is():
    # FragmentConfig.piece_axis_aligned: a thin strip of mixed-colour pixels along an outline
    # (3 x 24 px, horizontal) just past the forearm's end, at its depth, is elongated ACROSS the
    # forearm's axis: not a hand continuing it. The same strip turned along the axis is joined.
    skin = np.zeros((480, 640), bool)
    depth = np.zeros((480, 640), np.float32)
    skin[200:266, 300:312] = True
    depth[200:266, 300:312] = Z
    rim = skin.copy()
    rim[268:271, 294:318] = True  # across, centred under the forearm, 2 px below its end
    depth[268:271, 294:318] = Z
    joined, n = rejoin_fragments(rim, depth, INTR)
    assert n == 0 and (joined == rim).all()
    cfg = SegmentationConfig(fragments=FragmentConfig(piece_axis_aligned=False))
    assert rejoin_fragments(rim, depth, INTR, config=cfg)[1] == 1  # the rule is what keeps it apart
    along = skin.copy()
    along[268:292, 304:307] = True  # 24 x 3 px along the axis
    depth[268:292, 304:307] = Z
    joined, n = rejoin_fragments(along, depth, INTR)
    assert n == 1 and joined[along].all()
