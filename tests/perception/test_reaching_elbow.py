"""Lower-arm sides: a forearm reaching at the camera has its elbow at its farther end (SeparationConfig.reach_elbow_min_deg)."""

import dataclasses

import cv2
import numpy as np

from kinect_io.frames import KINECT_V1_INTRINSICS as K
from woz_console.perception.delaunay_split import RectCache
from woz_console.perception.lower_arm_sides import reaching_elbow_end, side_lower_arms
from woz_console.perception.segmentation_config import SeparationConfig

SHAPE = (480, 640)
MID_X, BODY_Z = 320.0, 1.3
PX_PER_M = K.fx / BODY_Z


def _forearm(depth, p0, p1, z0, z1, breadth_px=16):
    """A straight forearm strip from p0 (depth z0) to p1 (z1) drawn into depth; its mask."""
    m = np.zeros(SHAPE, np.uint8)
    cv2.line(m, p0, p1, 1, thickness=breadth_px)
    m = m > 0
    ys, xs = np.nonzero(m)
    d = np.array(p1, float) - np.array(p0, float)
    t = np.clip(((xs - p0[0]) * d[0] + (ys - p0[1]) * d[1]) / (d @ d), 0, 1)
    depth[ys, xs] = z0 + t * (z1 - z0)
    return m


def _scene(reach_z_hand, reach_z_elbow):
    """The person's right forearm hangs at its side (image left); the left one reaches across
    the midline towards the image left, its elbow by the chin, its hand raised in front."""
    depth = np.full(SHAPE, BODY_Z, np.float32)
    head = np.zeros(SHAPE, np.uint8)
    cv2.ellipse(head, (320, 150), (40, 55), 0, 0, 360, 1, -1)
    head = head > 0
    hanging = _forearm(depth, (250, 300), (232, 450), 1.38, 1.32)
    reaching = _forearm(depth, (330, 225), (120, 120), reach_z_elbow, reach_z_hand)
    return depth, head, hanging, reaching


def _sides(cfg, depth, head, hanging, reaching):
    return side_lower_arms([(hanging, False), (reaching, False)], head, [], midline_x_px=MID_X,
                           px_per_m=PX_PER_M, cfg=cfg, rects=RectCache(), notes=[],
                           depth_image_m=depth, intrinsics=K, person_depth_m=BODY_Z)


def test_a_forearm_reaching_across_the_midline_keeps_its_side():
    depth, head, hanging, reaching = _scene(reach_z_hand=0.66, reach_z_elbow=1.0)
    cfg = SeparationConfig()
    assert cfg.reach_elbow_min_deg > 0
    left, right = _sides(cfg, depth, head, hanging, reaching)
    assert left is reaching and right is hanging
    # its elbow is the farther end (by the chin), not the more lateral one (the hand)
    elbow = reaching_elbow_end(reaching, depth, K, PX_PER_M, cfg, BODY_Z)
    assert elbow is not None and abs(elbow[0] - 330) < 20
    # without the rule "the more lateral end is the elbow" picks the hand: sides swapped
    left, right = _sides(dataclasses.replace(cfg, reach_elbow_min_deg=0.0), depth, head, hanging, reaching)
    assert left is hanging and right is reaching


def test_a_forearm_in_the_image_plane_is_not_reaching():
    # the same forearm across the body at one depth (a hand raised to the other side): the
    # depth rule stays out; a hanging forearm tilted 10 cm in depth over its length neither
    depth, head, hanging, reaching = _scene(reach_z_hand=1.15, reach_z_elbow=1.2)
    cfg = SeparationConfig()
    assert reaching_elbow_end(reaching, depth, K, PX_PER_M, cfg, BODY_Z) is None
    assert reaching_elbow_end(hanging, depth, K, PX_PER_M, cfg, BODY_Z) is None
    assert _sides(cfg, depth, head, hanging, reaching) == \
        _sides(dataclasses.replace(cfg, reach_elbow_min_deg=0.0), depth, head, hanging, reaching)


def test_a_steep_forearm_with_its_hand_at_the_body_is_not_reaching():
    # a hand resting on the head behind its raised elbow: as steep as a reach (its elbow 0.4 m
    # nearer), but no end lies in front of the body -- its farther end is the hand
    depth, head, hanging, reaching = _scene(reach_z_hand=BODY_Z - 0.05, reach_z_elbow=BODY_Z - 0.05)
    raised = _forearm(depth, (420, 200), (345, 120), BODY_Z - 0.15, BODY_Z + 0.25)
    cfg = SeparationConfig()
    assert reaching_elbow_end(raised, depth, K, PX_PER_M, cfg, BODY_Z) is None
    assert reaching_elbow_end(raised, depth, K, PX_PER_M, dataclasses.replace(cfg, reach_hand_front_min_m=0.0),
                              BODY_Z) is not None
