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

import cv2
import numpy as np

from woz_console.perception.mask_views import as_u8, row_runs
from woz_console.perception.segmentation_config import SeparationConfig


def _row_runs(crop: np.ndarray, max_gap: int) -> list[list[tuple[int, int]]]:
    """Per row of a (h, w) bool crop, its runs of True as (start, end exclusive), runs apart by at
    most max_gap pixels joined (one vectorised pass over the crop, then Python per row)."""
    sr, sc, ec = row_runs(crop)
    rows: list[list[tuple[int, int]]] = [[] for _ in range(crop.shape[0])]
    for r, a, b in zip(sr.tolist(), sc.tolist(), ec.tolist()):
        runs = rows[r]
        if runs and a - runs[-1][1] <= max_gap:
            runs[-1] = (runs[-1][0], b)
        else:
            runs.append((a, b))
    return rows


def trace_face(mask: np.ndarray, px_per_m: float, cfg: SeparationConfig,
               expected_head_y_px: float | None = None, start_x_px: float | None = None) -> np.ndarray | None:
    """The face (+ neck) pixels of a region whose top is the forehead: a (H, W) bool mask, or None
    when no face can be traced (the region's top is not broad enough to be a face).

    mask: the region ((H, W) bool); px_per_m: pixels per metre at the head's depth;
    expected_head_y_px: the image row where the head skin's centroid should be (the face
    and neck end as far below it as the forehead is above it; None = the longest head skin).
    start_x_px: the image column the trace starts from (None = the median column of the
    region's top band, the forehead).
    """
    x0, y_top, w, h = cv2.boundingRect(as_u8(mask))
    if w == 0:
        return None
    x1, y_bot = x0 + w, y_top + h - 1
    band = mask[y_top:int(y_top + cfg.head_rows_top_band_m * px_per_m) + 1, x0:x1]
    c = float(np.median(np.nonzero(band)[1])) + x0 if start_x_px is None else float(start_x_px)
    max_w = cfg.head_max_breadth_m * px_per_m
    jump = cfg.head_rows_edge_jump_m * px_per_m
    gap = int(cfg.head_rows_gap_px)
    min_w = cfg.head_rows_min_breadth_m * px_per_m
    y_end = min(y_bot, int(y_top + cfg.head_rows_max_length_m * px_per_m))
    if expected_head_y_px is not None:
        y_end = min(y_end, int(round(2.0 * expected_head_y_px - y_top)))
    if y_end < y_top:
        return None
    runs_by_row = _row_runs(mask[y_top:y_end + 1, x0:x1], gap)
    face = np.zeros_like(mask)
    left = right = None  # the face's edges in the row above (crop columns; right exclusive)
    widest = 0.0
    for y in range(y_top, y_end + 1):
        runs = runs_by_row[y - y_top]
        if not runs:
            if left is None:
                continue
            break
        cc = c - x0
        hit = [r for r in runs if r[0] <= cc < r[1]]
        if not hit:
            if left is None:
                continue  # (a stray pixel above the forehead)
            # the run overlapping the face's columns above most
            ov = [min(b, right) - max(a, left) for a, b in runs]
            k = max(range(len(runs)), key=ov.__getitem__)
            if ov[k] < -gap:
                break
            hit = [runs[k]]
        a, b = hit[0]
        if left is not None:
            # A forearm joined on a side: that side keeps the face's edge from the row above.
            # (Edge jumps count once the face has been broader than any forearm: the crown's
            # outline runs nearly level, its edges move out fast from row to row. Past the
            # crown they count on: the chin narrows the face below a forearm's breadth again,
            # and a hand at the chin joins it there.)
            below_crown = widest >= min_w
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
