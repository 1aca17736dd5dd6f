"""The Pareto front of a sweep: the points no other beats on both energy and ZMP margin."""

from __future__ import annotations

import math
from collections.abc import Sequence

from toeid.sweep.row import SweepRow

__all__ = ["pareto_front"]


def pareto_front(rows: Sequence[SweepRow]) -> list[int]:
    """Indices of the rows not dominated in (lower energy, larger minimum ZMP margin).

    Only rows with both numbers finite take part (``ok`` and ``unstable`` points).

    Args:
        rows: The table's rows.

    Returns:
        The front's row indices, by increasing energy.
    """
    cand = [
        i
        for i, r in enumerate(rows)
        if math.isfinite(r.energy) and math.isfinite(r.min_zmp_margin_m)
    ]
    cand.sort(key=lambda i: (rows[i].energy, -rows[i].min_zmp_margin_m))
    front: list[int] = []
    best_margin = -math.inf
    for i in cand:
        if rows[i].min_zmp_margin_m > best_margin:
            front.append(i)
            best_margin = rows[i].min_zmp_margin_m
    return front
