"""Hands clasped in front (a Case 3b region away from the head): the same two lower arms on every frame of a still pose."""

from pathlib import Path

import cv2
import numpy as np

from kinect_io.frames import KINECT_V1_INTRINSICS as K
from woz_console.perception.delaunay_split import split_delaunay
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.separation import separate_regions
from woz_console.perception.types import Box, SkinRegion, SkinRegions

CFG = SegmentationConfig()
DATA = Path(__file__).resolve().parent / "data"
# Skin regions of three frames of one held pose (tuning seed 11, hold 33, 1.4 m): the person's
# right forearm lies across the belly, the left one hangs down, the hands meet below; the left
# forearm's upper piece was re-joined across a gap. Crops at (290, 300) of the 640x480 frame.
FRAMES = ("f7340", "f7367", "f7369")


def _region(name: str) -> SkinRegion:
    crop = cv2.imread(str(DATA / f"clasped_forearms_s11_{name}.png"), cv2.IMREAD_GRAYSCALE) > 0
    m = np.zeros((480, 640), bool)
    m[300:300 + crop.shape[0], 290:290 + crop.shape[1]] = crop
    x, y, w, h = cv2.boundingRect(m.astype(np.uint8))
    return SkinRegion(m, int(m.sum()), 0.0, 0.9, 1.14, Box(x, y, x + w, y + h), "two_touching")


def _head() -> SkinRegion:
    m = np.zeros((480, 640), np.uint8)
    cv2.ellipse(m, (369, 119), (30, 60), 0, 0, 360, 1, -1)
    m = m > 0
    return SkinRegion(m, int(m.sum()), 0.0, 0.6, 1.26, Box(339, 59, 400, 180), "head")


def _box(mask):
    x, y, w, h = cv2.boundingRect(mask.astype(np.uint8))
    return np.array([x, y, x + w, y + h], float)


def test_clasped_forearms_split_the_same_way_on_every_frame_of_a_still_pose():
    boxes = []
    for name in FRAMES:
        region = _region(name)
        sep = separate_regions(SkinRegions(region.mask | _head().mask, (region, _head())), midline_x_px=365.0,
                               depth_m=1.264, intrinsics=K, config=CFG, expected_head_px=(365.0, 122.1))
        assert sep.head is not None and sep.left_lower_arm is not None and sep.right_lower_arm is not None, name
        # the person's right forearm (image left, across the belly) and left one (image right)
        assert sep.right_lower_arm[330:360, 300:330].any() and not sep.left_lower_arm[330:360, 300:330].any()
        assert sep.left_lower_arm[320:340, 440:478].any() and not sep.right_lower_arm[320:340, 440:478].any()
        # every pixel of the region is one of the two lower arms (none ignored as an extra)
        assert ((sep.left_lower_arm | sep.right_lower_arm) == region.mask).all()
        boxes.append((_box(sep.left_lower_arm), _box(sep.right_lower_arm)))
    # II-E: a still pose's boxes stay within 2.5 % of the image (16 px across, 12 px down)
    tol = np.array([16, 12, 16, 12])
    for left, right in boxes[1:]:
        assert (np.abs(left - boxes[0][0]) <= tol).all() and (np.abs(right - boxes[0][1]) <= tol).all()


def test_delaunay_split_starts_in_the_largest_set_of_connected_triangles():
    # On this frame the first triangle inside the region had all its links across a notch of
    # the outline: the path search started there and found no path.
    res = split_delaunay(_region("f7369").mask, config=CFG.separation)
    assert res, res
    a, b = res
    assert min(a.sum(), b.sum()) > 0.15 * (a.sum() + b.sum())


def _mask(shapes):
    m = np.zeros((480, 640), np.uint8)
    for kind, args in shapes:
        if kind == "ellipse":
            cv2.ellipse(m, *args, 0, 0, 360, 1, -1)
        else:
            cv2.line(m, *args[:2], 1, thickness=args[2])
    return m > 0


def _skin_region(m, case, depth_m=2.0):
    x, y, w, h = cv2.boundingRect(m.astype(np.uint8))
    return SkinRegion(m, int(m.sum()), 0.0, 0.95, depth_m, Box(x, y, x + w, y + h), case)


def _hand_at_chin_scene(raised, across):
    """separate_regions(config) on a face at (360, 250) with a raised forearm and one across the
    body as three skin regions (head, lower arm, lower arm) at 2 m."""
    head = _mask([("ellipse", ((360, 250), (18, 34)))])
    regs = (_skin_region(head, "head"), _skin_region(raised, "lower_arm"), _skin_region(across, "lower_arm"))
    skin = SkinRegions(head | raised | across, regs)
    return lambda config: separate_regions(skin, config=config, midline_x_px=360.0, depth_m=2.0, intrinsics=K,
                                           expected_head_px=(360.0, 250.0))


def test_hand_at_the_chin_gives_the_sides_of_both_lower_arms():
    # Hand to chin, the other forearm under its elbow (tuning seed 23 hold 11, 2 m): the person's
    # left hand at the chin (image right of the midline), its elbow low on its own side; the
    # right forearm lies across the body, its hand beyond the left elbow -- farther from the
    # midline than its own elbow, so "the more lateral end is the elbow" reads it as a left arm.
    import dataclasses
    raised = _mask([("line", ((412, 340), (376, 286), 12))])  # elbow (412, 340) -> hand at the chin
    across = _mask([("line", ((326, 352), (424, 354), 12))])  # right elbow (326) -> hand past the left elbow
    separate = _hand_at_chin_scene(raised, across)
    sep = separate(CFG)
    assert sep.left_lower_arm is not None and (sep.left_lower_arm == raised).all()
    assert sep.right_lower_arm is not None and (sep.right_lower_arm == across).all()
    off = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation, hand_at_head_sides=False))
    sep = separate(off)
    assert (sep.left_lower_arm == across).all()  # the lateral-end rule alone swaps them


def test_hand_at_the_chin_with_its_elbow_in_front_of_the_chest_takes_its_side_from_the_other_arm():
    # Hand to chin, the elbow resting on the other hand (tuning seed 7 hold 1, 2.1 m): the
    # person's right hand at the chin, its elbow drawn in just image-right of the midline (in
    # front of the chest, where either arm's elbow can be); the left forearm lies under it, from
    # its elbow beside the chest (image right) to the hand below the right elbow. The elbow
    # beside the chest decides: the raised forearm is the person's right one.
    import dataclasses
    raised = _mask([("line", ((368, 340), (370, 282), 12))])  # right elbow (368, 340) -> hand at the chin
    across = _mask([("line", ((440, 358), (380, 358), 12))])  # left elbow (440) -> hand under the right elbow
    separate = _hand_at_chin_scene(raised, across)
    sep = separate(CFG)
    assert sep.right_lower_arm is not None and (sep.right_lower_arm == raised).all()
    assert sep.left_lower_arm is not None and (sep.left_lower_arm == across).all()
    off = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation, hand_at_head_elbow_outside_m=0.0,
                                                                  hand_at_head_support_gap_m=0.0))
    sep = separate(off)
    assert (sep.left_lower_arm == raised).all()  # its own end away from the head alone swaps them


def test_a_hand_holding_the_raised_elbow_gives_both_sides_from_its_own_elbow():
    # Hand to chin on the other arm with both elbows drawn in front of the chest: the raised
    # forearm's elbow (330, 340) rests on the other hand (325, 345); that forearm runs to its own
    # elbow at (385, 360), image right = the person's left, less lateral than its hand (so "the
    # more lateral end is the elbow" reads the hand), and neither elbow lies beside the chest.
    # The hand at the elbow marks the other end as the elbow: the raised forearm is the right one.
    import dataclasses
    raised = _mask([("line", ((330, 340), (352, 282), 12))])  # right elbow -> hand at the chin
    across = _mask([("line", ((385, 362), (325, 347), 12))])  # left elbow -> hand under the right elbow
    separate = _hand_at_chin_scene(raised, across)
    sep = separate(CFG)
    assert sep.right_lower_arm is not None and (sep.right_lower_arm == raised).all()
    assert sep.left_lower_arm is not None and (sep.left_lower_arm == across).all()
    off = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation, hand_at_head_support_gap_m=0.0))
    sep = separate(off)
    assert (sep.left_lower_arm == raised).all()  # without the support rule the sides swap


def test_a_case_3b_region_with_more_than_one_lower_arm_in_its_arm_piece_is_cut_as_case_4():
    # Face, a hand at the chin and the other forearm under that elbow, all one skin region at
    # 1.3 m that Table I's area bounds let pass as Case 3b: after the head is cut off, the rest
    # is larger than any lower arm (Case 2's own bound), so it is cut once more.
    import dataclasses
    head = _mask([("ellipse", ((400, 110), (30, 46)))])
    raised = _mask([("line", ((335, 330), (378, 160), 32))])  # the person's right forearm
    across = _mask([("line", ((322, 352), (482, 356), 30))])  # the left one, under its elbow
    m = head | raised | across
    region = _skin_region(m, "two_touching", 1.3)
    args = dict(midline_x_px=400.0, depth_m=1.3, intrinsics=K, expected_head_px=(400.0, 112.0))
    sep = separate_regions(SkinRegions(m, (region,)), config=CFG, **args)
    assert sep.head is not None and (sep.head & head).sum() > 0.9 * sep.head.sum()
    assert sep.left_lower_arm is not None and sep.right_lower_arm is not None
    assert (sep.left_lower_arm & across).sum() > 0.8 * sep.left_lower_arm.sum()
    assert (sep.right_lower_arm & raised).sum() > 0.8 * sep.right_lower_arm.sum()
    off = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation, case_4_from_3b=False))
    sep = separate_regions(SkinRegions(m, (region,)), config=off, **args)
    assert sep.right_lower_arm is None  # Table I's Case 3b alone: both forearms one lower arm


def test_forearms_stacked_across_the_body_one_hand_at_the_other_elbow_are_sided_as_crossed_arms():
    # A hand grasping the other elbow (tuning seed 7 hold 5, 2.5 m): both forearms lie across
    # the body, one above the other, as one skin region away from the head. The upper one runs
    # from its elbow at image right (the person's left) to its hand at the other elbow, image
    # left; the lower one from that elbow to its hand past the first one's elbow. Each hand is
    # the more lateral end, so that rule swapped both on every frame; who holds each end of
    # the region (Case 3a's rule) does not.
    import dataclasses
    upper = _mask([("line", ((300, 350), (420, 350), 16))])  # the person's left forearm
    lower = _mask([("line", ((330, 366), (450, 366), 16))]) & ~upper  # the right one
    m = upper | lower
    region = _skin_region(m, "two_touching", 2.5)
    head = _mask([("ellipse", ((375, 150), (14, 26)))])
    skin = SkinRegions(m | head, (region, _skin_region(head, "head", 2.5)))
    args = dict(midline_x_px=375.0, depth_m=2.5, intrinsics=K, expected_head_px=(375.0, 150.0))
    sep = separate_regions(skin, config=CFG, **args)
    assert sep.left_lower_arm is not None and sep.right_lower_arm is not None
    assert (sep.left_lower_arm & upper).sum() > 0.8 * sep.left_lower_arm.sum()
    assert (sep.right_lower_arm & lower).sum() > 0.8 * sep.right_lower_arm.sum()
    assert any("sided as crossed arms" in n for n in sep.notes)
    off = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation, two_arms_overlap_crossed=0.0))
    sep = separate_regions(skin, config=off, **args)
    assert (sep.left_lower_arm & lower).sum() > 0.8 * sep.left_lower_arm.sum()  # the lateral-end rule swaps them
