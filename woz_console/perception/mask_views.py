"""Mask helpers: zero-copy uint8 views of bool masks (for cv2's 0/1 uint8 images), label-set masks, row runs."""

from __future__ import annotations

import numpy as np


def as_u8(mask: np.ndarray) -> np.ndarray:
    """A bool mask seen as uint8 without a copy (a full-frame astype costs about as much as a
    boundingRect); other dtypes are converted."""
    return mask.view(np.uint8) if mask.dtype == np.bool_ else mask.astype(np.uint8)


def label_mask(labels: np.ndarray, labs) -> np.ndarray:
    """np.isin(labels, labs) through a lookup table (labels are small non-negative ints)."""
    labs = [int(k) for k in labs]
    if len(labs) == 1:
        return labels == labs[0]
    lut = np.zeros(max(int(labels.max(initial=0)), max(labs, default=0)) + 1, bool)
    lut[labs] = True
    return lut.take(labels)  # (lut[labels]'s result; take is ~3x faster on a 2-D index array)


def row_runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The runs of True along each row of a (h, w) bool mask: (rows, starts, ends) intp arrays,
    run i covering columns [starts[i], ends[i]) of row rows[i], in row-major order."""
    h, w = mask.shape
    pad = np.zeros((h, w + 2), np.int8)
    pad[:, 1:-1] = mask
    d = np.diff(pad, axis=1)
    rows, starts = np.nonzero(d == 1)
    _, ends = np.nonzero(d == -1)  # (row-major: each row's ends in the order of its starts)
    return rows, starts, ends
