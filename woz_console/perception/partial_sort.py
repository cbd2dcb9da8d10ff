"""Order statistics by a partial sort (np.partition): np.median / np.percentile without their overhead.

np.median and np.percentile cost ~10x a partition on the few-thousand-element arrays of the
segmentation steps, which call them many times per frame. Two flavours, kept apart because
their callers' results are pinned by tests and equivalence checks:
- percentile / median: Python floats, interpolated in float64 (the foreground's thresholds);
- np_percentile / np_median: numpy's own result bit for bit, in the input's dtype (the trunks,
  skin regions and fragments, which replaced np.median / np.percentile calls in place).
"""

from __future__ import annotations

import math

import numpy as np


def percentile(x: np.ndarray, q: float) -> float:
    """np.percentile(x, q) (linear interpolation, same result) by a partial sort: several times
    faster on the small and mid-sized arrays of this module (np.percentile's overhead dominates)."""
    x = np.ravel(x)
    n = x.size
    pos = q / 100.0 * (n - 1)
    lo = int(math.floor(pos))
    hi = min(lo + 1, n - 1)
    part = np.partition(x, (lo, hi)) if hi != lo else np.partition(x, lo)
    a, b = float(part[lo]), float(part[hi])
    t = pos - lo
    # numpy's _lerp: from the nearer end, so t = 0 and t = 1 give the end values exactly
    return b - (b - a) * (1.0 - t) if t >= 0.5 else a + (b - a) * t


def median(x: np.ndarray) -> float:
    """np.median(x) by a partial sort (same result)."""
    return percentile(x, 50.0)


def np_median(v: np.ndarray):
    """np.median(v) of a 1-D array without NaNs, bit for bit (its partition and mean of the middle
    one or two) without np.median's overhead (~10x a partition on these few-thousand arrays)."""
    n = v.size
    lo, hi = (n - 1) // 2, n // 2
    part = np.partition(v, (lo, hi)) if hi != lo else np.partition(v, lo)
    return part[lo:hi + 1].mean()


def np_percentile(v: np.ndarray, q: float, *, weak: bool = True):
    """np.percentile(v, q) of a 1-D array without NaNs, bit for bit, by a partial sort.

    weak=True: as np.percentile(v, 2.0) (a Python float q: the interpolation in v's dtype);
    weak=False: as one element of np.percentile(v, [2.0, 98.0]) (a float64 result).
    """
    n = v.size
    pos = (n - 1) * (q / 100)
    if pos >= n - 1:
        lo = hi = n - 1
        t = 0.0  # (numpy's weight differs here, but both ends are the maximum)
    else:
        lo = int(pos)  # pos >= 0: floor
        hi = lo + 1
        t = pos - lo
    part = np.partition(v, (lo, hi)) if hi != lo else np.partition(v, lo)
    a, b = part[lo], part[hi]
    diff = b - a  # in v's dtype, as numpy's _lerp
    if weak:
        return b - diff * (1 - t) if t >= 0.5 else a + diff * t
    a, b, diff = np.float64(a), np.float64(b), np.float64(diff)
    return b - diff * (1 - t) if t >= 0.5 else a + diff * t
