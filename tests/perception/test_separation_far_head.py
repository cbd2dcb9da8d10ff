"""Step 5: a Case 1 region away from the head position is not the head -- the face + a raised
forearm (one elongated region) is still separated, and the Case 1 region is one lower arm."""

import cv2
import numpy as np

from kinect_io.frames import KINECT_V1_INTRINSICS as K
from woz_console.perception.separation import separate_regions
from woz_console.perception.types import Box, SkinRegion, SkinRegions

Z = 3.4  # (tuning seed 12 --poses 30 hold 23: hand to chin on the other arm at 3.4 m)
PPM = K.fx / Z


def _px(m: float) -> int:
    return int(round(m * PPM))


def _scene():
    """Face 0.16 x 0.24 m at (320, 150); the person's right forearm raised flush beside it, its
    hand at the cheek (one region with the face); the left forearm across the chest under its
    elbow, foreshortened to 0.16 m, a 0.14 m hand past a narrower wrist (compact at 3.4 m)."""
    cx, cy = 320, 150
    face = np.zeros((480, 640), np.uint8)
    cv2.ellipse(face, (cx, cy), (_px(0.08), _px(0.12)), 0, 0, 360, 1, -1)
    raised = np.zeros_like(face)
    x = cx - _px(0.08) - _px(0.03)
    cv2.line(raised, (x, cy - _px(0.05)), (x, cy + _px(0.40)), 1, thickness=_px(0.07))
    across = np.zeros_like(face)
    y = cy + _px(0.42)
    cv2.line(across, (x, y), (x + _px(0.16), y), 1, thickness=_px(0.08))
    cv2.line(across, (x + _px(0.16), y), (x + _px(0.19), y), 1, thickness=_px(0.04))
    cv2.ellipse(across, (x + _px(0.26), y), (_px(0.07), _px(0.045)), 0, 0, 360, 1, -1)
    across[(raised > 0)] = 0
    return face > 0, (raised > 0) & ~(face > 0), across > 0, (float(cx), float(cy))


def _region(mask, case):
    x, y, w, h = cv2.boundingRect(mask.astype(np.uint8))
    return SkinRegion(mask, int(mask.sum()), 0.0, 0.9, Z, Box(x, y, x + w, y + h), case)


def _iou(a, b):
    return (a & b).sum() / max(1, (a | b).sum())


def test_a_case_1_region_away_from_the_head_does_not_stop_the_face_from_being_separated():
    face, raised, across, head_px = _scene()
    at_face = face | raised
    regions = SkinRegions(at_face | across, (_region(at_face, "lower_arm"), _region(across, "head")))
    sep = separate_regions(regions, midline_x_px=head_px[0], depth_m=Z, intrinsics=K, expected_head_px=head_px)
    assert sep.head is not None and _iou(sep.head, face) > 0.8
    arms = [m for m in (sep.left_lower_arm, sep.right_lower_arm) if m is not None]
    assert len(arms) == 2
    # the forearm across the chest is one lower arm, whole (not cut at its wrist)
    assert max(_iou(m, across) for m in arms) > 0.95
    assert max(_iou(m, raised) for m in arms) > 0.7
