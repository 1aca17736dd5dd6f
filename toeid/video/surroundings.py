"""How busy a marker's surroundings are: the spread of the ring just outside it."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["ring_radii", "ring_spread"]


def ring_radii(radius: float) -> tuple[float, float]:
    """Inner and outer radius [px] of the ring just outside a marker of ``radius``."""
    return 1.3 * radius + 2.0, 1.3 * radius + 5.0


def ring_spread(crop: NDArray[np.generic], x: float, y: float, radius: float) -> float | None:
    """Spread (median absolute deviation) of the ring of :func:`ring_radii` about (x, y).

    The ring is where :class:`toeid.video.markers.Blob` measured its ``ring_spread``.

    Args:
        crop: (H, W) grey window or colour score.
        x: Centre column in the window [px].
        y: Centre row in the window [px].
        radius: Marker radius [px].

    Returns:
        The spread [grey levels or score], or None where the ring leaves the window.
    """
    r_in, r_out = ring_radii(radius)
    h = math.ceil(r_out) + 1
    ix, iy = round(x), round(y)
    if ix - h < 0 or iy - h < 0 or ix + h + 1 > crop.shape[1] or iy + h + 1 > crop.shape[0]:
        return None
    patch = crop[iy - h : iy + h + 1, ix - h : ix + h + 1].astype(np.float32)
    g = np.arange(-h, h + 1, dtype=np.float32)
    d2 = (g[None, :] - (x - ix)) ** 2 + (g[:, None] - (y - iy)) ** 2
    vals = patch[(d2 >= r_in * r_in) & (d2 <= r_out * r_out)]
    k = vals.size // 2
    dev = np.abs(vals - np.partition(vals, k)[k])
    return float(np.partition(dev, k)[k])
