"""The rigid-foot robot of a toes-vs-rigid comparison, with a chosen heel-off pivot.

A rigid foot rotates in heel-off about its sole's front edge. Where that edge lies is
what the comparison hinges on and the paper does not state it: at the toed foot's tip
(``tip``, the whole foot made rigid), at the toe joint axis (``toe-axis``, a foot as long
as the toed foot's sole), or at any distance ahead of the ankle.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from toeid.errors import ParameterError

if TYPE_CHECKING:
    from toeid.robot import FootGeometry, Robot

__all__ = ["ankle_lift", "pivot_distance", "with_heel_off_pivot"]


def pivot_distance(foot: FootGeometry, pivot: float | str | None) -> float:
    """Distance of the rigid foot's heel-off pivot ahead of the ankle [m].

    Args:
        foot: The toed foot's geometry.
        pivot: ``None`` or ``"tip"`` (the toed foot's tip), ``"toe-axis"`` (its toe joint
            axis), or a distance ahead of the ankle [m].

    Returns:
        The distance [m].
    """
    if pivot is None or pivot == "tip":
        return float(foot.ankle_to_tip)
    if pivot == "toe-axis":
        return float(foot.ankle_to_toe_joint)
    if isinstance(pivot, str):
        raise ParameterError(f"rigid_pivot {pivot!r}: give tip, toe-axis or a distance in m")
    return float(pivot)


def ankle_lift(foot: FootGeometry, lever: float, heel_off: float) -> float:
    """Rise of the ankle when the foot rotates by a heel-off angle about a ground pivot [m].

    The ankle lies ``L_an`` above the ground and ``lever`` behind the pivot, so after a
    rotation q it stands at ``L_an·cos q + lever·sin q``.

    Args:
        foot: The foot geometry (``ankle_height`` L_an) [m].
        lever: Pivot distance ahead of the ankle [m].
        heel_off: Heel-off angle Q_fb [rad].

    Returns:
        The rise [m].
    """
    h = foot.ankle_height
    return float(h * math.cos(heel_off) + lever * math.sin(heel_off) - h)


def with_heel_off_pivot(rigid: Robot, distance: float) -> Robot:
    """A rigid-foot robot whose sole ends (and pivots in heel-off) ``distance`` ahead of the ankle.

    The sole's tip contact frame is moved along the foot to the pivot, and the foot
    geometry shortened or lengthened to match; masses and inertias stay the same.

    Args:
        rigid: A robot loaded with rigid feet.
        distance: Pivot distance ahead of the ankle [m].

    Returns:
        The robot (``rigid`` itself when the pivot is already there).

    Raises:
        ParameterError: ``rigid`` has toes, or the distance is not ahead of the heel edge.
    """
    import pinocchio as pin

    if not rigid.rigid_feet:
        raise ParameterError("the heel-off pivot is an option of a rigid-foot robot")
    foot = rigid.foot
    if math.isclose(distance, foot.ankle_to_tip, abs_tol=1e-12):
        return rigid
    if not distance > 0:
        raise ParameterError(f"rigid_pivot must lie ahead of the ankle, got {distance} m")
    if distance > foot.ankle_to_toe_joint:
        new_foot = dataclasses.replace(foot, toe_length=distance - foot.ankle_to_toe_joint)
    else:
        # a rigid foot has no toe axis: only its length (ankle_to_tip) matters
        new_foot = dataclasses.replace(
            foot, ankle_to_toe_joint=0.5 * distance, toe_length=0.5 * distance
        )
    model = pin.Model(rigid.model)
    shift = pin.SE3(np.eye(3), np.array([distance - foot.ankle_to_tip, 0.0, 0.0]))
    frames = {}
    for side, names in rigid.frames.items():
        tip = model.frames[model.getFrameId(names["tip"])]
        name = f"{side}_heel_off_pivot"
        model.addFrame(
            pin.Frame(name, tip.parentJoint, tip.placement * shift, pin.FrameType.OP_FRAME),
            False,
        )
        frames[side] = {**names, "tip": name}
    return dataclasses.replace(rigid, model=model, foot=new_foot, frames=frames)
