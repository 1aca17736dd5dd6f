"""A robot whose passive toe link is longer or shorter: the toe link stretched along the foot.

The toe link of a robot file is a plate hinged on the toe axis, lying along the foot (+x of
the toe joint frame). A toe of length ``L`` instead of the robot's ``L0`` is that link
stretched along x by ``s = L / L0`` at unchanged width, thickness and material:

- every frame carried by the toe joint (the toe contact at ``L/2``, the tip at ``L``) has
  its x scaled by ``s``;
- the mass scales by ``s`` (``M' = s·M``), the centre of mass moves to ``(s·cx, cy, cz)``;
- the inertia about the centre of mass is that of the stretched mass distribution: with
  the second moments ``Σ = ½·tr(I)·1 − I`` (``Σxx = ∫x² dm`` …), ``Σ' = s·D·Σ·D`` with
  ``D = diag(s, 1, 1)`` (so ``Σxx`` scales by ``s³``, ``Σyy`` and ``Σzz`` by ``s``, ``Σxz``
  by ``s²``), and ``I' = tr(Σ')·1 − Σ'``. It stays positive definite and keeps the
  triangle inequality. For a uniform plate ``L × w × t`` this is exactly the plate
  ``sL × w × t`` (``Iyy = M'·(s²L² + t²)/12``…).

The rest of the robot is unchanged (the sole, its frames, K, C, rest angle, limits), so the
total mass changes by ``2·(s − 1)·M``. The moment about the toe axis J + M·L² grows about
as ``s³``; the toe's natural frequency √(K/J) follows (paper Eq. 9).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ParameterError
from toeid.robot.feet import toe_link_inertia
from toeid.robot.model import SIDES, TOE_JOINT, Robot
from toeid.robot.params import FootGeometry

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["max_toe_length", "with_toe_length"]


def max_toe_length(foot: FootGeometry) -> float:
    """Longest toe link a foot carries [m]: the sole behind the toe axis, L_ab + L_af.

    A toe link longer than the rest of the sole (heel edge to toe axis) would make the
    toe, not the sole, the foot; the planner's heel-off and the Eq. 9 pendulum assume the
    sole carries the robot and the toe is its front part.

    Args:
        foot: The robot's foot geometry.

    Returns:
        ``foot.ankle_to_heel + foot.ankle_to_toe_joint`` [m].
    """
    return float(foot.ankle_to_heel + foot.ankle_to_toe_joint)


def with_toe_length(robot: Robot, length: float) -> Robot:
    """The robot with both toe links stretched to ``length`` (see the module docstring).

    Args:
        robot: A robot with passive toes.
        length: Toe joint axis to the sole tip [m], in (0, :func:`max_toe_length`].

    Returns:
        The robot (``robot`` itself when its toe already has that length). Its
        ``foot.toe_length``, contact frames, toe-link inertias, ``toe_link`` and ``mass``
        follow the new length; ``source["toe_length_m"]`` records it.

    Raises:
        ParameterError: Rigid feet, or a length ≤ 0 or over :func:`max_toe_length`
            (``key="toe_length"``).
    """
    import pinocchio as pin

    foot = robot.foot
    if robot.rigid_feet or not robot.toe_joints:
        raise ParameterError(
            f"robot {robot.name!r} has rigid feet: no toe link to lengthen", key="toe_length"
        )
    longest = max_toe_length(foot)
    if not (math.isfinite(length) and 0 < length <= longest):
        raise ParameterError(
            f"toe_length {length:g} m: must be > 0 and at most the sole behind the toe axis, "
            f"L_ab + L_af = {longest:g} m, on robot {robot.name!r}",
            key="toe_length",
        )
    if length == foot.toe_length:
        return robot
    s = length / foot.toe_length
    model = pin.Model(robot.model)
    for side in SIDES:
        jid = model.getJointId(f"{side}_{TOE_JOINT}")
        model.inertias[jid] = _stretch(model.inertias[jid], s)
        for fid, frame in enumerate(model.frames):
            if frame.parentJoint != jid or frame.type == pin.FrameType.JOINT:
                continue
            old = frame.placement
            xyz = np.asarray(old.translation, dtype=np.float64).copy()
            xyz[0] *= s
            new = pin.SE3(np.asarray(old.rotation), xyz)
            if frame.inertia.mass > 0:  # a frame's own inertia, in the frame
                frame.inertia = new.actInv(_stretch(old.act(frame.inertia), s))
            frame.placement = new
            model.frames[fid] = frame
    return dataclasses.replace(
        robot,
        model=model,
        mass=float(pin.computeTotalMass(model)),
        foot=dataclasses.replace(foot, toe_length=float(length)),
        toe_link=toe_link_inertia(model, f"{SIDES[0]}_{TOE_JOINT}"),
        source={**robot.source, "toe_length_m": repr(float(length))},
    )


def _stretch(inertia: pin.Inertia, s: float) -> pin.Inertia:
    """Inertia of a body (in its joint frame) stretched by ``s`` along x, mass scaled by s."""
    com = np.asarray(inertia.lever, dtype=np.float64) * np.array([s, 1.0, 1.0])
    moments = np.asarray(inertia.inertia, dtype=np.float64)
    second = 0.5 * np.trace(moments) * np.eye(3) - moments
    d = np.diag([s, 1.0, 1.0])
    stretched: NDArray[np.float64] = s * d @ second @ d
    about_com = np.trace(stretched) * np.eye(3) - stretched
    import pinocchio

    return pinocchio.Inertia(s * float(inertia.mass), com, about_com)
