"""Small geometry and bookkeeping helpers shared by the Eq. 11 solvers."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.contacts import ContactPatch

__all__ = ["ZERO_ROW", "Active", "cross3", "ground_axes", "skew"]

#: Rows of A below this magnitude are unsolved (a swinging passive toe).
ZERO_ROW = 1e-12


class Active(NamedTuple):
    """A patch in contact at one sample: frame pose and wrench basis."""

    patch: ContactPatch
    frame_id: int
    rotation: NDArray[np.float64]
    origin: NDArray[np.float64]
    basis: NDArray[np.float64]
    side: str


def skew(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """Skew matrix [p]× with [p]×·x = p × x."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def cross3(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """3-vector cross product (``np.cross`` costs ~40 µs per call at this size)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def ground_axes(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """Columns x, y, z of the ground frame under a patch: z up, x along the patch's x."""
    cx, cy = float(rotation[0, 0]), float(rotation[1, 0])
    norm = (cx * cx + cy * cy) ** 0.5
    if norm < 1e-9:
        cx, cy, norm = 1.0, 0.0, 1.0
    cx, cy = cx / norm, cy / norm
    return np.array([[cx, -cy, 0.0], [cy, cx, 0.0], [0.0, 0.0, 1.0]])
