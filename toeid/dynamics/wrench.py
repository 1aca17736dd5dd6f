"""The contact-wrench formulas of Eq. 11, each written once and vectorised over samples.

Every function takes stacks of samples (a leading ``N`` axis) and is the only place its
formula lives: the ground frame under a patch, the resultant of several wrenches about
the world origin, the ZMP (centre of pressure on the ground plane) of a resultant, and
the unilateral / friction-cone / centre-of-pressure checks of one patch.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.contacts import ContactPatch

__all__ = [
    "ZERO_ROW",
    "cross",
    "ground_axes",
    "patch_violations",
    "resultant",
    "zmp_of",
]

F64 = NDArray[np.float64]
Flags = NDArray[np.bool_]

#: Rows of A below this magnitude are unsolved (a swinging passive toe).
ZERO_ROW = 1e-12


def cross(a: F64, b: F64) -> F64:
    """Row-wise cross product of (..., 3) arrays (``np.cross`` costs ~20 µs per call)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def ground_axes(rotation: F64) -> F64:
    """Ground frame under patches: z up, x along each patch frame's x axis projected flat.

    Args:
        rotation: Patch frame orientations in the world (N, 3, 3).

    Returns:
        (N, 3, 3) whose columns are the ground x, y, z axes in world coordinates; a patch
        whose x axis points straight up or down gets the world axes.
    """
    cx, cy = rotation[:, 0, 0], rotation[:, 1, 0]
    norm = np.hypot(cx, cy)
    flat = norm < 1e-9
    safe = np.where(flat, 1.0, norm)
    cx = np.where(flat, 1.0, cx / safe)
    cy = np.where(flat, 0.0, cy / safe)
    out = np.zeros((len(rotation), 3, 3))
    out[:, 0, 0], out[:, 1, 0] = cx, cy
    out[:, 0, 1], out[:, 1, 1] = -cy, cx
    out[:, 2, 2] = 1.0
    return out


def resultant(origins: list[F64], wrenches: list[F64], n: int) -> tuple[F64, F64]:
    """Sum of world-axes wrenches, the moments taken about the world origin.

    Args:
        origins: Per patch, (N, 3) point each wrench is expressed at [m].
        wrenches: Per patch, (N, 6) wrench [Fx, Fy, Fz, Mx, My, Mz] [N, N·m].
        n: Number of samples N (the sum of no wrench is zero).

    Returns:
        Force (N, 3) [N] and moment about the origin (N, 3) [N·m].
    """
    force = np.zeros((n, 3))
    moment = np.zeros((n, 3))
    for o, w in zip(origins, wrenches, strict=True):
        force += w[:, :3]
        moment += w[:, 3:] + cross(o, w[:, :3])
    return force, moment


def zmp_of(force: F64, moment: F64, height: float, min_load: float) -> F64:
    """Point on the ground plane where a resultant has no horizontal moment (the ZMP).

    ``x = (h·Fx − My) / Fz``, ``y = (Mx + h·Fy) / Fz`` for moments about the world
    origin and a ground plane at height ``h`` (Vukobratović's ZMP of the ground reactions).

    Args:
        force: (N, 3) resultant force [N].
        moment: (N, 3) resultant moment about the world origin [N·m].
        height: Ground plane height h [m].
        min_load: Vertical force [N] at or below which the point is undefined.

    Returns:
        (N, 2) [m]; NaN where ``Fz <= min_load``.
    """
    fz = force[:, 2]
    loaded = fz > min_load
    safe = np.where(loaded, fz, 1.0)
    x = (height * force[:, 0] - moment[:, 1]) / safe
    y = (moment[:, 0] + height * force[:, 1]) / safe
    return np.where(loaded[:, None], np.column_stack((x, y)), np.nan)


def patch_violations(
    patch: ContactPatch,
    rotation: F64,
    wrench: F64,
    *,
    friction: float,
    force_tol: float,
    cop_tol: float,
) -> tuple[Flags, Flags, Flags]:
    """Which samples of one patch pull, slip or tip.

    Args:
        patch: The patch (its kind and extent in its frame).
        rotation: (N, 3, 3) patch frame orientations.
        wrench: (N, 6) world-axes wrench at the patch frame origin [N, N·m].
        friction: Friction coefficient μ of the cone check.
        force_tol: Force tolerance [N] (normal force and friction).
        cop_tol: Relative tolerance of the centre-of-pressure bounds.

    Returns:
        ``pull`` (normal force below −tol), ``cop_outside`` (centre of pressure beyond
        the patch extent), ``friction`` (tangential force outside μ·Fz), each (N,).
    """
    n = len(wrench)
    fz = wrench[:, 2]
    pull = fz < -force_tol
    none = np.zeros(n, dtype=bool)
    if patch.kind == "point":
        return pull, none, none
    axes = ground_axes(rotation)
    # force and moment in the ground frame under the patch (z up, x along it)
    f = np.einsum("nij,ni->nj", axes, wrench[:, :3])
    m = np.einsum("nij,ni->nj", axes, wrench[:, 3:])
    fzp = np.maximum(fz, 0.0)
    slip = np.hypot(f[:, 0], f[:, 1]) > friction * fzp + force_tol
    tol = cop_tol * np.abs(fz) + 1e-3 * force_tol
    (x0, x1), (y0, y1) = patch.x_range, patch.y_range
    cop = (m[:, 0] > y1 * fzp + tol) | (-m[:, 0] > -y0 * fzp + tol)
    if patch.kind == "surface":
        cop |= (-m[:, 1] > x1 * fzp + tol) | (m[:, 1] > -x0 * fzp + tol)
    return pull, cop, slip
