"""A validated toed biped (:class:`Robot`) and the conventions every part of toeid shares.

Conventions (shared by every part of toeid):

- Free-flyer root on the URDF's root link (the pelvis); ``q = [x, y, z, qx, qy, qz, qw,
  joints...]`` and ``v = [v_lin, ω, joint rates...]`` in Pinocchio's order, which is not
  the URDF order: always map joints by name (:meth:`Robot.q_index`).
- World x forward, y left, z up. Pitch joints turn about +y, roll about +x, yaw about +z,
  so a positive knee angle bends the knee, a positive ankle pitch puts the toes down and a
  positive toe angle bends the toe link down relative to the sole. In heel-off the toe
  joint angle is negative (the paper's Eq. 9 angle is counter-clockwise in the x–z plane,
  i.e. the opposite sign).
- At ``q`` = neutral the legs are straight, the feet flat and every joint frame is
  aligned with the pelvis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import ModelError
from toeid.robot.params import FootGeometry

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "AXIS_TOL",
    "DEFAULT_ROBOT",
    "GEOMETRY_TOL",
    "JOINT_AXES",
    "LEG_JOINTS",
    "PARENT_JOINT",
    "SIDES",
    "TOE_JOINT",
    "JointLimits",
    "LegGeometry",
    "Robot",
    "ToeLink",
]

DEFAULT_ROBOT = Path(__file__).resolve().parents[2] / "data" / "robots" / "surena3_like.yaml"
SIDES = ("r", "l")
LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
TOE_JOINT = "toe"
JOINT_AXES = {
    "hip_yaw": (0.0, 0.0, 1.0),
    "hip_roll": (1.0, 0.0, 0.0),
    "hip_pitch": (0.0, 1.0, 0.0),
    "knee": (0.0, 1.0, 0.0),
    "ankle_pitch": (0.0, 1.0, 0.0),
    "ankle_roll": (1.0, 0.0, 0.0),
    "toe": (0.0, 1.0, 0.0),
}
PARENT_JOINT = {
    "hip_roll": "hip_yaw",
    "hip_pitch": "hip_roll",
    "knee": "hip_pitch",
    "ankle_pitch": "knee",
    "ankle_roll": "ankle_pitch",
    "toe": "ankle_roll",
}
GEOMETRY_TOL = 1e-3  # [m] agreement of URDF placements with the robot file's foot geometry
AXIS_TOL = 1e-9


@dataclass(frozen=True)
class JointLimits:
    """Range and actuator limits of one joint.

    Attributes:
        lower: Lower end of the range in [rad].
        upper: Upper end of the range in [rad].
        peak_torque: Actuator peak torque in [N·m]; ``inf`` for a passive joint.
        max_speed: Actuator maximum speed in [rad/s]; ``inf`` for a passive joint.
    """

    lower: float
    upper: float
    peak_torque: float = math.inf
    max_speed: float = math.inf


@dataclass(frozen=True)
class LegGeometry:
    """What the analytic leg IK needs (Kajita et al. 2014, §2.5).

    Attributes:
        hip_offset: Hip centre (where the roll and pitch axes cross, on the yaw axis) in
            the pelvis frame, in [m], shape (3,).
        thigh: Hip centre to knee axis, in [m].
        shank: Knee axis to ankle centre, in [m].
        sole_offset: Sole frame in the foot (ankle) frame, in [m], shape (3,).
    """

    hip_offset: NDArray[np.float64]
    thigh: float
    shank: float
    sole_offset: NDArray[np.float64]


@dataclass(frozen=True)
class ToeLink:
    """Inertial data of one toe link, in its toe joint frame (paper Eq. 9).

    Attributes:
        mass: M in [kg].
        com: Centre of mass in the toe joint frame, in [m], shape (3,).
        inertia_about_joint: J + M·L², the moment about the joint axis, in [kg·m²].
        inertia_about_com: J, the moment about the axis through the COM, in [kg·m²].
    """

    mass: float
    com: NDArray[np.float64]
    inertia_about_joint: float
    inertia_about_com: float


@dataclass(frozen=True, eq=False)
class Robot:
    """A validated toed biped.

    Attributes:
        model: The ``pinocchio.Model`` (free-flyer root; ``nq = 7 + n``, ``nv = 6 + n``).
        name: Robot name.
        mass: Total mass in [kg].
        actuated_joints: The 12 leg joints, right leg first, hip to ankle.
        toe_joints: ``("r_toe", "l_toe")``, or ``()`` for rigid feet.
        toe_stiffness: K in [N·m/rad].
        toe_damping: C in [N·m·s/rad].
        toe_rest_angle: Toe angle with the spring relaxed in [rad].
        foot: Foot geometry (L_an, L_af, L_ab, toe length, sole width).
        frames: ``side -> {"sole", "toe", "heel", "tip", "ankle", "toe_joint"} -> frame
            name``. ``toe_joint`` is a frame on the toe axis (fixed to the foot for rigid
            feet); ``ankle`` is the ankle roll joint frame.
        limits: Per joint name, range and actuator limits.
        legs: Per side, the geometry the analytic IK uses.
        toe_link: Inertial data of a toe link (merged into the foot for rigid feet).
        rigid_feet: True when the toe joints are locked into the feet.
        source: Robot file and URDF paths and their SHA-256.
    """

    model: pin.Model
    name: str
    mass: float
    actuated_joints: tuple[str, ...]
    toe_joints: tuple[str, ...]
    toe_stiffness: float
    toe_damping: float
    toe_rest_angle: float
    foot: FootGeometry
    frames: dict[str, dict[str, str]]
    limits: dict[str, JointLimits]
    legs: dict[str, LegGeometry]
    toe_link: ToeLink
    rigid_feet: bool = False
    source: dict[str, str] = field(default_factory=dict)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the non-root joints in Pinocchio order."""
        return tuple(self.model.names[2:])

    def q_index(self, name: str) -> int:
        """Index of joint ``name`` in ``q``.

        Raises:
            ModelError: No such joint.
        """
        return int(self.model.joints[self._joint_id(name)].idx_q)

    def v_index(self, name: str) -> int:
        """Index of joint ``name`` in ``v`` (and ``a``, ``tau``).

        Raises:
            ModelError: No such joint.
        """
        return int(self.model.joints[self._joint_id(name)].idx_v)

    def neutral(self) -> NDArray[np.float64]:
        """Configuration with straight legs, flat feet, toes at rest, pelvis at the origin.

        Returns:
            ``q``, shape (nq,).
        """
        import pinocchio as pin

        q = np.asarray(pin.neutral(self.model), dtype=np.float64).copy()
        for name in self.toe_joints:
            q[self.q_index(name)] = self.toe_rest_angle
        return q

    def standing(self) -> NDArray[np.float64]:
        """Neutral configuration with the pelvis raised so the soles are on z = 0.

        Returns:
            ``q``, shape (nq,).
        """
        q = self.neutral()
        leg = self.legs["r"]
        q[2] = -(leg.hip_offset[2] - leg.thigh - leg.shank + leg.sole_offset[2])
        return q

    def _joint_id(self, name: str) -> int:
        if not self.model.existJointName(name):
            raise ModelError(
                f"robot {self.name!r} has no joint {name!r}; joints: {', '.join(self.joint_names)}"
            )
        return int(self.model.getJointId(name))

    def summary(self) -> str:
        """A few lines for the terminal."""
        feet = "rigid feet" if self.rigid_feet else "passive toes"
        leg = self.legs["r"]
        return "\n".join(
            [
                f"robot {self.name}: {self.mass:.2f} kg, {self.model.nv - 6} joints, {feet}",
                f"  leg: thigh {leg.thigh:.4f} m, shank {leg.shank:.4f} m, "
                f"hip offset y ±{abs(leg.hip_offset[1]):.4f} m",
                f"  foot: L_an {self.foot.ankle_height} m, L_af {self.foot.ankle_to_toe_joint} m,"
                f" L_ab {self.foot.ankle_to_heel} m, toe {self.foot.toe_length} m",
                f"  toe: K {self.toe_stiffness:.6g} N·m/rad, C {self.toe_damping:.6g} N·m·s/rad,"
                f" J about joint {self.toe_link.inertia_about_joint:.4g} kg·m²",
            ]
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain description (no model) for writers."""
        return {
            "name": self.name,
            "mass_kg": self.mass,
            "rigid_feet": self.rigid_feet,
            "actuated_joints": list(self.actuated_joints),
            "toe_joints": list(self.toe_joints),
            "toe_stiffness": self.toe_stiffness,
            "toe_damping": self.toe_damping,
            "toe_rest_angle": self.toe_rest_angle,
            "foot": self.foot,
            "frames": self.frames,
            "limits": self.limits,
            "source": self.source,
        }
