"""Zero-copy uint8 views of bool masks, for the cv2 calls that take 0/1 uint8 images."""

from __future__ import annotations

import numpy as np


def as_u8(mask: np.ndarray) -> np.ndarray:
    """A bool mask seen as uint8 without a copy (a full-frame astype costs about as much as a
    boundingRect); other dtypes are converted."""
    return mask.view(np.uint8) if mask.dtype == np.bool_ else mask.astype(np.uint8)
