"""The face traced by rows in a skin region that also holds the forearms (hand at the chin, Fig. 4a)."""

import dataclasses

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics
from woz_console.perception.head_rows import trace_face
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.separation import separate_regions
from woz_console.perception.types import Box, SkinRegion, SkinRegions

K = CameraIntrinsics(fx=525.0, fy=525.0, cx=320.0, cy=240.0, width=640, height=480)
CFG = SegmentationConfig()
PPM = 525.0 / 2.0  # pixels per metre at 2 m


def _scene(rng=None):
    """Face 0.15 x 0.27 m at (300, 150), the person's right forearm raised flush beside it (its
    elbow (330, 250), the hand at the cheek) and the left forearm under that elbow (its elbow
    (400, 262)), at 2 m; rng: a one-pixel ragged outline (skin-map noise)."""
    face = np.zeros((480, 640), np.uint8)
    cv2.ellipse(face, (300, 150), (20, 36), 0, 0, 360, 1, -1)
    raised = np.zeros_like(face)
    cv2.line(raised, (330, 250), (326, 150), 1, thickness=18)
    across = np.zeros_like(face)
    cv2.line(across, (400, 262), (338, 258), 1, thickness=16)
    m = (face | raised | across) > 0
    if rng is not None:
        edge = m ^ cv2.erode(m.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        m = m & ~(edge & (rng.random(m.shape) < 0.3))
        grow = cv2.dilate(m.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool) & ~m
        m = m | (grow & (rng.random(m.shape) < 0.3))
    return m, face > 0, (raised > 0) & ~(face > 0), (across > 0) & ~(raised > 0)


def _iou(a, b):
    return (a & b).sum() / max(1, (a | b).sum())


def _box(m):
    x, y, w, h = cv2.boundingRect(m.astype(np.uint8))
    return np.array([x, y, x + w, y + h])


def _separate(m, config=CFG):
    region = SkinRegion(m, int(m.sum()), 0.0, 0.9, 2.0, Box(*_box(m)), "all_three")
    return separate_regions(SkinRegions(m, (region,)), midline_x_px=300.0, depth_m=2.0, intrinsics=K,
                            config=config, expected_head_px=(300.0, 160.0))


def test_the_face_is_traced_without_the_forearm_laid_beside_it():
    m, face, raised, _ = _scene()
    traced = trace_face(m, PPM, CFG.separation, expected_head_y_px=160.0)
    assert traced is not None
    assert _iou(traced, face) > 0.9
    assert (traced & raised).sum() < 0.05 * raised.sum()


def test_a_region_top_broader_than_any_head_is_no_face():
    m = np.zeros((480, 640), bool)
    m[100:200, 200:300] = True  # 0.38 m broad from its first row
    assert trace_face(m, PPM, CFG.separation) is None


def test_head_and_both_forearms_stay_put_when_the_outline_moves_a_pixel():
    # The Delaunay necks of such a region moved between chin, wrist and elbow from frame to
    # frame (tuning seed 7 hold 1); the traced face and the strips move by the noise only.
    boxes = {"head": [], "right": [], "left": []}
    for seed in range(6):
        m, face, raised, across = _scene(np.random.default_rng(seed))
        sep = _separate(m)
        assert any("head traced by rows" in n for n in sep.notes)
        assert _iou(sep.head, face) > 0.85
        assert _iou(sep.right_lower_arm, raised) > 0.7  # image left of the other = the person's right
        assert _iou(sep.left_lower_arm, across) > 0.7
        for k, part in (("head", sep.head), ("right", sep.right_lower_arm), ("left", sep.left_lower_arm)):
            boxes[k].append(_box(part))
    for k, b in boxes.items():
        spread = np.ptp(np.array(b), axis=0).max()
        assert spread <= 0.025 * 640, (k, b)  # within II-E's 2.5 % box tolerance


def test_head_rows_off_keeps_the_delaunay_cuts():
    m, *_ = _scene()
    off = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation, head_rows=False))
    sep = _separate(m, off)
    assert not any("head traced by rows" in n for n in sep.notes)


def test_a_hand_joining_the_face_at_the_chin_stays_out_of_it():
    """The chin narrows the face below a forearm's breadth again; a hand at the chin joining it
    there is still a forearm laid beside it (edge jumps count past the crown: tuning seed 11
    hold 2, hand to chin at 2.8 m, the face took the hand on a third of the frames and its box
    and the forearm's jumped by 2-9 %)."""
    face = np.zeros((480, 640), np.uint8)
    cv2.ellipse(face, (300, 150), (20, 36), 0, 0, 360, 1, -1)
    raised = np.zeros_like(face)
    raised[170:260, 309:327] = 1  # against the face's side from the cheek down past the chin
    m = (face | raised) > 0
    traced = trace_face(m, PPM, CFG.separation, expected_head_y_px=160.0)
    assert traced is not None
    arm = (raised > 0) & ~(face > 0)
    assert (traced & arm).sum() < 0.05 * arm.sum()
    assert _box(traced)[2] <= _box(face > 0)[2] + 1
