"""Each lower arm on its own side: the side of the upper arm its skin joins, continuous in depth (after step 6)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from kinect_io.body import PartLabel
from woz_console.perception.kinect_noise import kinect_edge_threshold_m
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig
from woz_console.perception.types import Box

_FOREARMS = (PartLabel.LEFT_LOWER_ARM, PartLabel.RIGHT_LOWER_ARM)
_UPPER_ARMS = (PartLabel.LEFT_UPPER_ARM, PartLabel.RIGHT_UPPER_ARM)


@dataclass(frozen=True)
class SideEvidence:
    """How much of each lower arm's outline touches each upper arm on one surface.

    contact_m[i][j]: lower arm i (0 = labelled left, 1 = right) against upper arm j (0 = left,
    1 = right), as outline length in metres (contact pixels / (reach px x px_per_m)); straight / swapped: the sums
    for the current labels and for the two lower arms exchanged. reason: why no evidence
    (a lower arm or an upper arm missing), else "".
    """

    contact_m: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    reason: str = ""

    @property
    def straight_m(self) -> float:
        return self.contact_m[0][0] + self.contact_m[1][1]

    @property
    def swapped_m(self) -> float:
        return self.contact_m[0][1] + self.contact_m[1][0]


def side_evidence(lab: np.ndarray, depth_m: np.ndarray, px_per_m: float,
                  config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG) -> SideEvidence:
    """Contacts of each lower arm with each upper arm in a label crop and its depth (same shape).

    A contact is an upper-arm pixel within ArmSideConfig.reach_m of the lower arm whose depth
    lies within the Kinect v1 surface-continuity threshold (the foreground's edge rule:
    kinect_edge_threshold_m) of the lower arm's depths next to it: the two are one surface
    there, as a forearm and its own upper arm are at the elbow. A hand resting on the other
    arm lies in front of it (a step of the hand's thickness), so it counts far less.
    """
    cfg = config.trunks
    arms = [lab == int(p) for p in _FOREARMS]
    uppers = [lab == int(p) for p in _UPPER_ARMS]
    if not (arms[0].any() and arms[1].any()):
        return SideEvidence(reason="one lower arm")
    if not (uppers[0].any() and uppers[1].any()):
        # (one upper arm alone cannot be weighed: a forearm lying across the body touches the
        # other side's upper arm along its length, its own elbow then hidden)
        return SideEvidence(reason="an upper arm hidden")
    r = max(1, int(round(cfg.side_reach_m * px_per_m)))
    kernel = np.ones((2 * r + 1, 2 * r + 1), np.uint8)
    z = depth_m.astype(np.float32, copy=False)
    out = []
    for a in arms:
        x, y, w, h = cv2.boundingRect(a.view(np.uint8))
        y0, x0 = max(0, y - r), max(0, x - r)
        y1, x1 = min(lab.shape[0], y + h + r), min(lab.shape[1], x + w + r)
        sa, sz = a[y0:y1, x0:x1], z[y0:y1, x0:x1]
        valid = sa & (sz > 0)
        # the nearest and farthest lower-arm depth within the reach of each pixel
        zmax = cv2.dilate(np.where(valid, sz, np.float32(0)), kernel)
        zmin = cv2.erode(np.where(valid, sz, np.float32(1e3)), kernel)
        # (the edge threshold only at the upper-arm pixels within reach: few of the box's)
        side = np.where(uppers[0][y0:y1, x0:x1], np.int8(1), np.int8(0))
        side[uppers[1][y0:y1, x0:x1]] = 2
        at = np.flatnonzero((side > 0) & (zmax > 0) & (sz > 0))
        zc = sz.ravel()[at]
        thr = kinect_edge_threshold_m(np.maximum(zc, np.float32(0.3)), config.foreground)
        cont = (zc <= zmax.ravel()[at] + thr) & (zc >= zmin.ravel()[at] - thr)
        n = np.bincount(side.ravel()[at][cont], minlength=3)
        # (the contact pixels fill a band r pixels deep along the outline: / r -> its length)
        out.append((float(n[1]) / (r * px_per_m), float(n[2]) / (r * px_per_m)))
    return SideEvidence((out[0], out[1]))


def _stacked_across(lab: np.ndarray, overlap_min: float) -> bool:
    """Both lower arms lie across the body (wider than tall), one above the other: the
    narrower one's columns lie at least overlap_min within the other's
    (SeparationConfig.two_arms_overlap_crossed, separation's own test for crossed forearms).
    Each hand then rests on or tucks round the other arm -- beside its upper arm, on one
    surface with it -- so upper-arm contact weighs both pairings alike (tuning seed 5 hold 3,
    arms crossed at 1.5 m: 22 cm of "exchanged" contact against 10 cm, the forearms sided right
    by who holds each end of their region). 0 = off."""
    if overlap_min <= 0:
        return False
    rects = [cv2.boundingRect((lab == int(p)).view(np.uint8)) for p in _FOREARMS]
    if any(w <= h for _, _, w, h in rects):
        return False
    (xa, _, wa, _), (xb, _, wb, _) = rects
    return max(0, min(xa + wa, xb + wb) - max(xa, xb)) >= overlap_min * min(wa, wb)


def assign_arm_sides(labels: np.ndarray, depth_m: np.ndarray, box: Box, px_per_m: float,
                     config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG) -> tuple[np.ndarray, tuple[str, ...]]:
    """Exchange the two lower arms' labels when their upper-arm contacts clearly say so.

    labels: the (H, W) step-6 labels (upper arms from the trunk's sides); box: the person's.
    The skin-only left/right answer stands unless the exchanged pairing's contact exceeds
    the current one's by TrunkConfig.side_margin_ratio and by side_min_contact_m (a tie, or
    an upper arm hidden, keeps it). Returns (labels -- a new array when changed --, notes).
    """
    cfg = config.trunks
    if not cfg.arm_sides:
        return labels, ()
    crop = labels[box.y0:box.y1, box.x0:box.x1]
    if _stacked_across(crop, config.separation.two_arms_overlap_crossed):
        return labels, ()
    ev = side_evidence(crop, depth_m[box.y0:box.y1, box.x0:box.x1], px_per_m, config)
    if ev.reason:
        return labels, ()
    s, t = ev.swapped_m, ev.straight_m
    # (Measured, session 5: the frames whose sides the skin-only rule gets wrong are mostly
    # those with an upper arm not found -- crossed / grasped forearms draw the upper arms in
    # over the chest's sides, where step 6 labels them upper trunk -- so this exchanges few:
    # tuning seed 7 --poses 10, 1 of 42 swapped held frames, seed 23 none of 29.)
    if s < cfg.side_margin_ratio * t or s - t < cfg.side_min_contact_m:
        return labels, ()
    out = labels.copy()
    c = out[box.y0:box.y1, box.x0:box.x1]
    l_, r_ = c == int(PartLabel.LEFT_LOWER_ARM), c == int(PartLabel.RIGHT_LOWER_ARM)
    c[l_] = int(PartLabel.RIGHT_LOWER_ARM)
    c[r_] = int(PartLabel.LEFT_LOWER_ARM)
    return out, (f"sides: lower arms exchanged (upper-arm contact {s * 100:.0f} cm vs {t * 100:.0f} cm)",)
