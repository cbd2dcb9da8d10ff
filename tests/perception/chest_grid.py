"""A constructed chest for trunk-surface tests: lateral/height grids, its curved surface and noisy depth."""
from __future__ import annotations

import numpy as np


def curved_chest(shape=(150, 120), seed=5):
    """A chest 2 m away, 0.32 m broad (an elliptic section 0.17 m half-breadth, 0.12 m deep):
    lateral/height grids (m), its surface and depth with 4 mm noise. -> (lat, hts, chest, depth)."""
    lat = np.linspace(-0.16, 0.16, shape[1])[None, :] * np.ones((shape[0], 1))
    hts = np.linspace(0.45, 0.0, shape[0])[:, None] * np.ones((1, shape[1]))
    chest = 2.0 + 0.12 * (1.0 - np.sqrt(np.clip(1.0 - (lat / 0.17) ** 2, 0.0, 1.0)))
    depth = chest + np.random.default_rng(seed).normal(0.0, 0.004, chest.shape)
    return lat, hts, chest, depth
