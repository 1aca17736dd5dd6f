"""Pelvis keypoints of Eqs. 5–7: forward position, sideways sway and height over a walk.

The pelvis starts and ends at rest over the feet. In each step it passes from
``pelvis_behind_at_ss_start`` behind the stance foot at the start of single support to
``pelvis_ahead_at_ss_end`` ahead of it at its end (Eq. 5), sways toward the stance
foot (Eq. 6) and rises from its lowest height in double support to its highest in
mid single support (Eq. 7).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from toeid.gait.params import GaitParams
from toeid.gait.spline import Knot, QuinticSpline, fit_quintic_spline

__all__ = ["Side", "plan_pelvis"]

Side = Literal["r", "l"]


def plan_pelvis(
    g: GaitParams,
    starts: list[float],
    sides: list[Side],
    holds: dict[str, list[float]],
    end_ds: float,
    duration: float,
) -> tuple[QuinticSpline, QuinticSpline, QuinticSpline]:
    """Pelvis keypoints of Eqs. 5–7 over the walk, at rest at both ends."""
    td, ts = g.double_support_time, g.single_support_time
    # From standing at t = 0 the pelvis eases into the first step over start_time + T_d.
    x_knots = [Knot(0.0, 0.0, 0.0, 0.0)]
    y_knots = [Knot(0.0, 0.0, 0.0, 0.0)]
    z_knots = [Knot(0.0, g.pelvis_height_min, 0.0, 0.0)]
    count = {"r": 0, "l": 0}
    n = len(starts)
    for k, t0 in enumerate(starts):
        swing = sides[k]
        stance: Side = "l" if swing == "r" else "r"
        x_st = holds[stance][count[stance]]
        count[swing] += 1
        sign = 1.0 if stance == "l" else -1.0
        behind, ahead = g.pelvis_behind_at_ss_start, g.pelvis_ahead_at_ss_end
        if k == 0:
            # The start step begins over both feet (no step back) and ends a fifth of a
            # steady DS advance further ahead, so the pelvis is up to speed for step 2.
            behind = 0.0
            ahead += (g.stride_length - g.pelvis_behind_at_ss_start - ahead) / 5
        if k == n - 1:
            ahead = 0.0  # the last step lands beside the stance foot: stop over it
        x_knots += [Knot(t0 + td, x_st - behind), Knot(t0 + td + ts, x_st + ahead)]
        y_knots += [
            Knot(t0 + td, sign * g.pelvis_sway_ds),
            Knot(t0 + td + ts / 2, sign * g.pelvis_sway_max),
            Knot(t0 + td + ts, sign * g.pelvis_sway_ds),
        ]
        z_knots += [
            Knot(t0 + td / 2, g.pelvis_height_min),
            Knot(t0 + td + ts / 2, g.pelvis_height_max),
        ]
    x_last = holds[sides[-1]][-1]
    x_knots.append(Knot(duration, x_last, 0.0, 0.0))
    y_knots.append(Knot(duration, 0.0, 0.0, 0.0))
    z_knots += [
        Knot(end_ds + td / 2, g.pelvis_height_min),
        Knot(duration, g.pelvis_height_min, 0.0, 0.0),
    ]
    # x and y: a C² cubic's knot rates keep the pelvis speed even across DS and SS
    # (the ZMP follows the pelvis acceleration); z: no overshoot of the heights.
    xs = fit_quintic_spline(x_knots, shape="cubic")
    # The pelvis never walks backwards at a keypoint (the cubic's estimate can dip).
    xs = QuinticSpline(xs.t, xs.y, np.maximum(xs.v, 0.0), xs.a)
    return (
        xs,
        fit_quintic_spline(y_knots, shape="cubic"),
        fit_quintic_spline(z_knots, shape="monotone"),
    )
