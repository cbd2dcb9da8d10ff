"""Trunk sections seen by a depth camera: a turned section's depth extent and, with its flanks hidden, its quadric and centre.

A trunk's horizontal section is an ellipse of depth/breadth `ratio` (anthropometry, DEPTH_RATIO in
ellipsoids) turned about the vertical; these functions give what such a section shows to the
camera (section_depth2) and, where arms in front hide its flanks (hands clasped in front of the
belly), the section as broad as its widest measured rows (hidden_flank_quadric) and its centre
behind each visible point (hidden_flank_centre). Split out of ellipsoids.py unchanged.
"""

from __future__ import annotations

import numpy as np


def hidden_flank_quadric(Q_ll: np.ndarray, Q_lv: np.ndarray, across: np.ndarray, slope: float,
                          half_breadth_m: float, ratio: float) -> np.ndarray:
    """The local quadric (view basis) of a section whose flanks are hidden: as broad as measured across the view.

    The visible middle's lateral spread under-reads the breadth (Q_ll across), but the depth's
    slope against the across direction over any middle symmetric about the centre is the whole
    section's (the front surface is a sheared half-ellipse, k x - d sqrt(1 - x^2 / A^2): its even
    part adds no slope). So the across variance becomes A^2 = half_breadth_m^2, its covariances
    scale with it (the slope k and the lateral correlation kept), and the depth extent is the
    turned section's (section_depth2), as for a fully visible part.
    """
    E = np.stack([across, np.array([-across[1], across[0]])], axis=1)  # (a, b) <- (across, perp)
    ll = E.T @ Q_ll @ E
    lv = E.T @ Q_lv
    scale = half_breadth_m / float(np.sqrt(ll[0, 0]))
    ll[0, :] *= scale
    ll[:, 0] *= scale
    lv[0] = slope * half_breadth_m ** 2
    Q_ll, Q_lv = E @ ll @ E.T, E @ lv
    d2 = section_depth2(half_breadth_m ** 2, slope, ratio)
    Q_local = np.empty((3, 3))
    Q_local[:2, :2] = Q_ll
    Q_local[:2, 2] = Q_local[2, :2] = Q_lv
    Q_local[2, 2] = d2 + float(Q_lv @ np.linalg.solve(Q_ll, Q_lv))
    return Q_local


def hidden_flank_centre(local: np.ndarray, weights: np.ndarray, across: np.ndarray, slope: float,
                         half_breadth_m: float, ratio: float) -> float:
    """How far behind the points' mean (along the line of sight) a section's centre lies, from each visible point.

    The section: projected half-breadth A = half_breadth_m across the view, depth/breadth
    `ratio`, turned as the depth's slope against the across direction says (section_depth2):
    in the (across, depth) plane its shape matrix is [[A^2, k A^2], [k A^2, d^2 + k^2 A^2]]. Its
    front surface at lateral offset x from the centre lies g(x) (< 0) in front of it, so each
    visible point at (x_i, z_i) puts the centre at z_i - g(x_i); their weighted mean is the
    answer. The lateral centre is the points' mean (flanks hidden on both sides alike: hands
    clasped in front, hands on both hips). For a whole front sampled uniformly this is the cap
    moments' mu_w d; for the middle of a front alone it is larger (the middle is the nearest part).
    local: (N, 3) points minus their mean in the view basis (lateral a, lateral b, depth).
    """
    q = half_breadth_m * half_breadth_m
    d2 = section_depth2(q, slope, ratio)
    Q2 = np.array([[q, slope * q], [slope * q, d2 + slope * slope * q]])
    P = np.linalg.inv(Q2)
    x = np.clip(local[:, :2] @ across, -0.98 * half_breadth_m, 0.98 * half_breadth_m)
    disc = np.maximum((P[0, 1] * x) ** 2 - P[1, 1] * (P[0, 0] * x * x - 1.0), 0.0)
    g = (-P[0, 1] * x - np.sqrt(disc)) / P[1, 1]
    return float(weights @ (local[:, 2] - g))


def section_depth2(q_across: float, slope: float, ratio: float) -> float:
    """The depth extent d^2 (Schur complement) of a section of depth/breadth `ratio` seen with this across-variance and slope.

    A section of semi-axes A (breadth) and B = ratio A turned by theta about the vertical is
    seen with q = A^2 (c^2 + ratio^2 s^2), slope k = (1 - ratio^2) t / (1 + ratio^2 t^2)
    (t = tan theta) and d^2 = det Q / q = A^2 B^2 / q. Solving for t (the root with |t| below
    1 / ratio: the breadth, not the depth, across the view) gives d^2 = ratio^2 q (1 + t^2)^2
    / (1 + ratio^2 t^2)^2; at theta = 0 that is the plain ratio^2 q. (ratio^2 q alone, the
    projected breadth times the ratio, under-reads a section turned by 35 deg as ~25 deg.)
    """
    r2 = ratio * ratio
    k = slope
    if abs(1.0 - r2) < 1e-9 or abs(k) < 1e-12:
        t = 0.0 if abs(1.0 - r2) < 1e-9 else k / (1.0 - r2)
    else:
        disc = (1.0 - r2) ** 2 - 4.0 * k * k * r2
        # beyond the largest slope such a section can show (|k| = (1 - r^2) / 2r, at t = 1/r): t = 1/r
        t = ((1.0 - r2) - np.sqrt(disc)) / (2.0 * k * r2) if disc > 0 else np.sign(k) / ratio
    g = (1.0 + t * t) / (1.0 + r2 * t * t)
    return float(r2 * q_across * g * g)
