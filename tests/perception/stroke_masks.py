"""Constructed skin masks for the separation tests: thick line strokes (forearms, hands, faces drawn as lines)."""

import cv2
import numpy as np


def lines(shape, *segments):
    """(mask, [one mask per segment]) of thick lines ((x0, y0), (x1, y1), thickness)."""
    out, parts = np.zeros(shape, np.uint8), []
    for p0, p1, t in segments:
        p = np.zeros(shape, np.uint8)
        cv2.line(p, p0, p1, 1, thickness=t)
        parts.append(p > 0)
        out |= p
    return out > 0, parts
