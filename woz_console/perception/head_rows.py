"""The face in a skin region that also holds forearms (hand at the chin): the head's rows traced down from the forehead.

A hand at the chin with the other forearm under its elbow makes face, both forearms and any
bare upper arm one skin region (paper Fig. 4a). Cutting it at its Delaunay necks (Case 3b / 4)
landed on a different neck from frame to frame (chin, wrist, elbow, a sleeve's edge), so the
head's and lower arms' boxes jumped and II-E never saw the pose held. Here the face is traced
row by row from the region's top (the forehead: a hand at the chin lies below it): in each row
the run of skin under the face's centre is the face while it is no broader than any head
and its edges do not jump outwards by a forearm's half breadth in one row (a forearm laid
beside the face joins it there: the face keeps its edges from the row above); it ends at the
collar: as far below the head skin's expected centroid as the forehead is above it (or the
longest head skin region), below which the collar is (the head skin's centroid, expected_head_px, lies about
half-way down it). A one-pixel change of the outline moves the face by that pixel, not to another neck.
"""

from __future__ import annotations

import numpy as np

from woz_console.perception.segmentation_config import SeparationConfig


def _runs(row: np.ndarray, max_gap: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Starts and ends (exclusive) of the runs of True in a 1-D bool array, runs apart by at
    most max_gap pixels joined."""
    d = np.diff(np.concatenate(([0], row.view(np.uint8), [0])).astype(np.int8))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    if max_gap > 0 and starts.size > 1:
        keep = starts[1:] - ends[:-1] > max_gap  # gaps kept open
        starts = np.concatenate((starts[:1], starts[1:][keep]))
        ends = np.concatenate((ends[:-1][keep], ends[-1:]))
    return starts, ends


def trace_face(mask: np.ndarray, px_per_m: float, cfg: SeparationConfig,
               expected_head_y_px: float | None = None) -> np.ndarray | None:
    """The face (+ neck) pixels of a region whose top is the forehead: a (H, W) bool mask, or None
    when no face can be traced (the region's top is not broad enough to be a face).

    mask: the region ((H, W) bool); px_per_m: pixels per metre at the head's depth;
    expected_head_y_px: the image row where the head skin's centroid should be (the face
    and neck end as far below it as the forehead is above it; None = the longest head skin).
    """
    ys, xs = np.nonzero(mask)
    if ys.size == 0:
        return None
    y_top, y_bot = int(ys.min()), int(ys.max())
    x0, x1 = int(xs.min()), int(xs.max()) + 1
    band = ys <= y_top + cfg.head_rows_top_band_m * px_per_m
    c = float(np.median(xs[band]))
    max_w = cfg.head_max_breadth_m * px_per_m
    jump = cfg.head_rows_edge_jump_m * px_per_m
    gap = int(cfg.head_rows_gap_px)
    min_w = cfg.head_rows_min_breadth_m * px_per_m
    y_end = min(y_bot, int(y_top + cfg.head_rows_max_length_m * px_per_m))
    if expected_head_y_px is not None:
        y_end = min(y_end, int(round(2.0 * expected_head_y_px - y_top)))
    face = np.zeros_like(mask)
    left = right = None  # the face's edges in the row above (crop columns; right exclusive)
    widest = 0.0
    for y in range(y_top, y_end + 1):
        row = mask[y, x0:x1]
        starts, ends = _runs(row, gap)
        if starts.size == 0:
            if left is None:
                continue
            break
        cc = c - x0
        k = np.flatnonzero((starts <= cc) & (cc < ends))
        if k.size == 0:
            if left is None:
                continue  # (a stray pixel above the forehead)
            # the run overlapping the face's columns above most
            ov = np.minimum(ends, right) - np.maximum(starts, left)
            k = np.array([int(np.argmax(ov))])
            if ov[k[0]] < -gap:
                break
        a, b = int(starts[k[0]]), int(ends[k[0]])
        if left is not None:
            # A forearm joined on a side: that side keeps the face's edge from the row above.
            # (Edge jumps count once the face is broader than any forearm: the crown's outline
            # runs nearly level, its edges move out fast from row to row.)
            below_crown = right - left >= min_w
            if (below_crown and left - a > jump) or (b - a > max_w and a < left):
                a = left
            if (below_crown and b - right > jump) or (b - a > max_w and b > right):
                b = right
        if b - a <= 0:
            break
        if b - a > max_w:
            return None  # broader than any head from the top: not a face
        face[y, x0 + a:x0 + b] = True
        widest = max(widest, b - a)
        left, right = a, b
        c = x0 + 0.5 * (a + b)
    if widest < min_w:  # no broader than a forearm
        return None
    return face
