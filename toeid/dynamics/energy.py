"""Joint power and energy measures, split by gait phase (paper §6.4, Fig. 14).

Power P = τ·θ̇ per joint. Energy measures over a trajectory (trapezoidal rule):

- ``energy``: ∫|P| dt, the paper's consumption measure;
- ``positive_work``: ∫max(P, 0) dt, what the drives must supply with no regeneration;
- ``net_work``: ∫P dt, with full regeneration of the joint's own negative work;
- bus energy: ∫max(Σⱼ Pⱼ, 0) dt, drives on a shared DC bus that pass regenerated
  power to each other but cannot store it.

Phases: ``DS`` (both feet on the ground), ``SS_stance`` and ``SS_swing`` (a joint's
leg is the stance or the swing leg in single support).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "PHASES",
    "phase_masks",
    "sample_weights",
]

PHASES = ("DS", "SS_stance", "SS_swing")


def sample_weights(t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Trapezoidal-rule weights w with ∫f dt ≈ Σ wᵢ·fᵢ [s].

    Args:
        t: Strictly increasing times (N,) [s].

    Returns:
        (N,) weights; phase sums of ``w·f`` add up to the whole trapezoid integral.
    """
    dt = np.diff(t)
    w = np.zeros_like(t)
    w[:-1] += 0.5 * dt
    w[1:] += 0.5 * dt
    return w


def phase_masks(
    contact: Mapping[str, NDArray[np.str_]], joints: Sequence[str]
) -> dict[str, NDArray[np.bool_]]:
    """Per phase, an (N, n_joints) mask of the samples where each joint is in it.

    Args:
        contact: ``r``/``l`` → (N,) contact labels.
        joints: Joint names beginning with ``r_`` or ``l_``.

    Returns:
        Phase name → mask; every (sample, joint) lies in exactly one phase, except in
        flight (no foot on the ground), which lies in none.
    """
    on = {s: np.asarray(contact[s]) != "swing" for s in ("r", "l")}
    ds = on["r"] & on["l"]
    n = len(ds)
    masks = {p: np.zeros((n, len(joints)), dtype=bool) for p in PHASES}
    for k, joint in enumerate(joints):
        side = joint[0]
        other = "l" if side == "r" else "r"
        masks["DS"][:, k] = ds
        masks["SS_stance"][:, k] = on[side] & ~on[other]
        masks["SS_swing"][:, k] = ~on[side] & on[other]
    return masks
