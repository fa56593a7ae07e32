"""Reflections of raw feature windows: the reference the anchor frame's mirror is tested against."""

import numpy as np

from geomagnav.learning.data import ANCHOR_VECTORS


def reflect_across(x, groups, phi_deg: float) -> np.ndarray:
    """Windows ``x`` (..., F) with every (north, east) vector of `ANCHOR_VECTORS` reflected
    across the line at bearing ``phi_deg``: v ↦ 2 (v·û) û − v; the other groups unchanged."""
    u = np.array([np.cos(np.radians(phi_deg)), np.sin(np.radians(phi_deg))])
    out = np.array(x, dtype=float, copy=True)
    for i, g in enumerate(groups):
        if g in ANCHOR_VECTORS:
            v = out[..., 2 * i : 2 * i + 2].copy()
            out[..., 2 * i : 2 * i + 2] = 2.0 * (v @ u)[..., None] * u - v
    return out
